// extract-forcechain: erosion of loose-fraction fines (or by internal moment) (METHODS 5).
#include "extract_common.hpp"
int main(int argc, char** argv) {
  return erodem::extract_main("extract-forcechain", erodem::erosion::Criterion::forcechain, true,
                              argc, argv);
}

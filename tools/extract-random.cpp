// extract-random: erosion by random removal of fines (METHODS 5).
#include "extract_common.hpp"
int main(int argc, char** argv) {
  return erodem::extract_main("extract-random", erodem::erosion::Criterion::random, false, argc,
                              argv);
}

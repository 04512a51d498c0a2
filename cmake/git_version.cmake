# Writes OUT with ERODEM_GIT_VERSION = "<BASE>+g<commit>[-dirty]" (BASE alone outside a git
# checkout), rewriting it only when it changes. Run at every build (CMakeLists.txt).
execute_process(COMMAND git -C "${SRC}" describe --always --dirty --abbrev=12 --exclude "*"
                OUTPUT_VARIABLE d RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(rc EQUAL 0 AND NOT d STREQUAL "")
  set(v "${BASE}+g${d}")
else()
  set(v "${BASE}")
endif()
file(WRITE "${OUT}.tmp" "#define ERODEM_GIT_VERSION \"${v}\"\n")
execute_process(COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${OUT}.tmp" "${OUT}")
file(REMOVE "${OUT}.tmp")

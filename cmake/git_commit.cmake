# Writes OUT (a header defining ERO_GIT_COMMIT) from the source tree's git commit, rewriting it
# only when the commit changed so that a build without a new commit recompiles nothing.
#   cmake -DSOURCE_DIR=... -DOUT=... [-DCOMMIT=...] -P git_commit.cmake
# COMMIT (the ERO_GIT_COMMIT cache variable) wins: a build from a tarball or a container's copy
# without .git names its commit that way; without either the commit is "unknown".
if(NOT COMMIT)
  execute_process(COMMAND git -C "${SOURCE_DIR}" rev-parse --short=12 HEAD
                  OUTPUT_VARIABLE COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE failed ERROR_QUIET)
  if(failed OR NOT COMMIT)
    set(COMMIT "unknown")
  else()
    execute_process(COMMAND git -C "${SOURCE_DIR}" status --porcelain --untracked-files=no
                    OUTPUT_VARIABLE changes OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(changes)
      string(APPEND COMMIT "-modified")
    endif()
  endif()
endif()
set(text "#pragma once\n#define ERO_GIT_COMMIT \"${COMMIT}\"\n")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()

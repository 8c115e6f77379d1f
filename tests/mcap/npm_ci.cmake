# CTest fixture: installs the MCAP validator's npm packages (package-lock.json)
# into the build tree. Fails, never skips, when npm is missing.
#   cmake -DNPM=<npm or NOTFOUND> -DDIR=<validator dir in the build tree> -P npm_ci.cmake
if(NOT NPM OR NPM MATCHES "NOTFOUND")
  message(FATAL_ERROR "npm not found: the MCAP validator (tests/mcap/validator) needs Node.js "
                      "and npm (Debian packages nodejs npm, see tools/setup-deps)")
endif()
execute_process(COMMAND ${NPM} ci --no-audit --no-fund --loglevel=error
                WORKING_DIRECTORY ${DIR} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "npm ci in ${DIR} failed (${rc}): is the npm registry reachable?")
endif()

# CTest fixture: installs the live view test clients' npm packages
# (tests/live_view/client/package-lock.json) into the build tree. Fails,
# never skips, when npm is missing or the registry unreachable.
#   cmake -DNPM=<npm or NOTFOUND> -DDIR=<client dir in the build tree> -P npm_ci.cmake
if(NOT NPM OR NPM MATCHES "NOTFOUND")
  message(FATAL_ERROR "npm not found: the live view tests (tests/live_view/client) need Node.js and npm "
                      "(Debian packages nodejs npm, see tools/setup-deps)")
endif()
execute_process(COMMAND ${NPM} ci --no-audit --no-fund --loglevel=error
                WORKING_DIRECTORY ${DIR} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "npm ci in ${DIR} failed (${rc}): is the npm registry reachable? The live view tests "
                      "need @foxglove/ws-protocol, @foxglove/omgidl-serialization, @foxglove/schemas, playwright-core")
endif()

# CTest fixture: installs the npm packages of a JavaScript test client
# (its package-lock.json) into the build tree with `npm ci`. Fails, never
# skips, when npm is missing or the registry unreachable. One script for every
# test folder with such a client (tests/mcap/validator, tests/live_view/client).
#   cmake -DNPM=<npm or NOTFOUND> -DDIR=<client dir in the build tree>
#         -DWHAT=<who needs the packages, for the messages> -P npm_ci.cmake
#   NPM : the npm program (find_program's result; NOTFOUND when missing)
#   DIR : the folder holding package.json and package-lock.json
#   WHAT: e.g. "the MCAP validator (tests/mcap/validator)"; starts the error messages
if(NOT WHAT)
  message(FATAL_ERROR "npm_ci.cmake: -DWHAT=<who needs the packages> is missing")
endif()
if(NOT DIR OR NOT EXISTS "${DIR}/package-lock.json")
  message(FATAL_ERROR "npm_ci.cmake: -DDIR='${DIR}' is not a folder with a package-lock.json (${WHAT})")
endif()
if(NOT NPM OR NPM MATCHES "NOTFOUND")
  message(FATAL_ERROR "npm not found: Node.js and npm are needed by ${WHAT} "
                      "(Debian packages nodejs npm, see tools/setup-deps)")
endif()
execute_process(COMMAND ${NPM} ci --no-audit --no-fund --loglevel=error
                WORKING_DIRECTORY ${DIR} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  # Name the packages (the dependencies of package.json) so that a reader
  # knows what could not be fetched.
  set(packages "")
  file(READ "${DIR}/package.json" manifest)
  string(JSON n ERROR_VARIABLE json_error LENGTH "${manifest}" dependencies)
  if(NOT json_error AND n GREATER 0)
    math(EXPR last "${n} - 1")
    foreach(i RANGE ${last})
      string(JSON name MEMBER "${manifest}" dependencies ${i})
      list(APPEND packages ${name})
    endforeach()
  endif()
  list(JOIN packages ", " packages)
  message(FATAL_ERROR "npm ci in ${DIR} failed (${rc}): is the npm registry reachable? "
                      "The packages of ${WHAT}: ${packages}")
endif()

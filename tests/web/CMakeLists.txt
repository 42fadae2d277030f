# viabd's HTTP/JSON API and its web page against a real viabd on loopback: the API with urllib
if(NOT VIAB_PYTHON3)
  set(VIAB_PYTHON3 /usr/bin/python3)
endif()
# (labels server, http), the page in headless Chromium driven through the DevTools protocol
# (label web; skipped, 77, where no chromium is installed).
add_test(NAME http_api COMMAND ${VIAB_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/http_api_test.py)
set_tests_properties(http_api PROPERTIES
  LABELS "server;http" TIMEOUT 180
  ENVIRONMENT "VIABD=$<TARGET_FILE:viabd>;VIAB_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")

add_test(NAME web_page COMMAND ${VIAB_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py)
set_tests_properties(web_page PROPERTIES
  LABELS "web;server" TIMEOUT 300 SKIP_RETURN_CODE 77
  ENVIRONMENT "VIABD=$<TARGET_FILE:viabd>;VIABSOLVE=$<TARGET_FILE:viabsolve>;VIAB_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")

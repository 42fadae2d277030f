# The Python client (client/python, package viab) against a real viabd on loopback (labels
# python, server). Skipped (77) only when a Python module it needs is missing.
if(NOT TARGET viab_python)
  return()
endif()
add_test(NAME python_client COMMAND ${VIAB_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/client_test.py)
set_tests_properties(python_client PROPERTIES
  LABELS "python;server" TIMEOUT 120 SKIP_RETURN_CODE 77
  ENVIRONMENT "VIABD=$<TARGET_FILE:viabd>;VIAB_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONPATH=${VIAB_PYTHON_PACKAGE_ROOT};PYTHONDONTWRITEBYTECODE=1")

# The predictor's Python package (python/aimppi_model): unit tests with
# Debian's interpreter, which has python3-torch (the `python3` first on PATH
# may not).
add_test(NAME python_model
         COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/python/tests
                 -p "test_model_*.py")
set_tests_properties(python_model PROPERTIES
                     ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python"
                     LABELS unit TIMEOUT 300)

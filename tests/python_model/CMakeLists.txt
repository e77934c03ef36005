# The predictor's Python package (python/aimppi/model): unit tests with
# Debian's interpreter, which has python3-torch (the `python3` first on PATH
# may not).
add_test(NAME python_model
         COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/python/tests
                 -p "test_model_*.py")
set_tests_properties(python_model PROPERTIES
                     ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python"
                     LABELS unit TIMEOUT 300)

# The shipped model scored against the simulator's counterfactual truth
# (docs/model_card.md, "Scored against the replay") on held-out situations that
# the aimppi program writes (python/tests/test_model_conditioning.py, about 2 min
# of CPU with the BLAS and malloc settings that python/aimppi/model/fastenv.py applies).
# python_model above also discovers that file but skips it: it has no AIMPPI_EXE.
if(TARGET aimppi_cli)
  set(_aimppi_cond_env PYTHONPATH=${PROJECT_SOURCE_DIR}/python AIMPPI_EXE=$<TARGET_FILE:aimppi_cli>)
  add_test(NAME python_model_conditioning
           COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/python/tests
                   -p "test_model_conditioning.py" -v)
  set_tests_properties(python_model_conditioning PROPERTIES
                       ENVIRONMENT "${_aimppi_cond_env}"
                       LABELS python TIMEOUT 900)
endif()

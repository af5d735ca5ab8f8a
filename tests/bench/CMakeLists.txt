# pace-eval-nav (bench/nav): episodes, resume, the report and its statistics, and the two forecast paths.
# bench/ is added after tests/, so the target is not known yet here: test the same conditions it is built under.
if(PACE_BUILD_BENCH)
  pace_add_test(nav_episode_test SOURCES nav_episode_test.cpp LIBS pace::nav_eval)
  pace_add_test(nav_eval_smoke_test SOURCES nav_eval_smoke_test.cpp LIBS pace::nav_eval)
  # results.md statistics (t quantile, paired differences, McNemar), episodes.csv formats, pace.png.
  pace_add_test(nav_report_test SOURCES nav_report_test.cpp LIBS pace::nav_eval)
  if(PACE_BUILD_MODELS AND PACE_BUILD_SERVICE)
    # In-process runtime vs a real pace-server on a loopback port the OS picks, and a case (e) episode,
    # with the random-weight model exported by the models.make_test_model fixture.
    pace_add_test(nav_forecast_test SOURCES nav_forecast_test.cpp LIBS pace::nav_eval pace::server
                  PROPERTIES FIXTURES_REQUIRED test_model)
  endif()
endif()

# bench/nav/compare_runs.py (standard library only): its exact McNemar p and driven-distance ratio against
# hand-computed values.
add_test(NAME python.compare_runs
         COMMAND ${PACE_PYTHON} -m unittest -v tests.bench.test_compare_runs
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

# bench/nav/trace_summary.py (standard library only): the shares of a hand-made trace.
add_test(NAME python.trace_summary
         COMMAND ${PACE_PYTHON} -m unittest -v tests.bench.test_trace_summary
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})

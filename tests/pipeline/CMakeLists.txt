wandrec_add_test(NAME test_pipeline
  SOURCES test_csv.cpp test_params.cpp test_stages.cpp test_smoothing.cpp test_keyframes.cpp
          test_experiments.cpp test_properties.cpp
  LIBS wandrec_pipeline LABELS unit)

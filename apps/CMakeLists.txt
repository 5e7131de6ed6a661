# Thin command-line tools: flags, wiring and output only; all logic lives in
# the library. Binaries land in build/bin/.
dynojepp_add_app(dynojepp_toy dynojepp_toy.cc)
dynojepp_add_app(dynojepp_render_sequence dynojepp_render_sequence.cc)
dynojepp_add_app(dynojepp_track_sequence dynojepp_track_sequence.cc)
dynojepp_add_app(dynojepp_bench_planning dynojepp_bench_planning.cc)
dynojepp_add_app(dynojepp_sim_run sim_run.cc)
dynojepp_add_app(dynojepp_bench_estimation dynojepp_bench_estimation.cc)
dynojepp_add_app(dynojepp_sim dynojepp_sim.cc)
dynojepp_add_app(dynojepp_experiments dynojepp_experiments.cc)
# Scenario names resolve against the source tree's data/ by default.
target_compile_definitions(dynojepp_sim PRIVATE DYNOJEPP_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_compile_definitions(dynojepp_experiments PRIVATE DYNOJEPP_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
dynojepp_add_app(dynojepp_validate_dataset dynojepp_validate_dataset.cc)
dynojepp_add_app(dynojepp_record dynojepp_record.cc)
dynojepp_add_app(dynojepp_replay dynojepp_replay.cc)
dynojepp_add_app(dynojepp_joint_run joint_run.cc)
dynojepp_add_app(dynojepp_bench dynojepp_bench.cc)
dynojepp_add_app(dynojepp_bench_joint dynojepp_bench_joint.cc)

# Every test writes under build/test_tmp (see roomex_test); this creates it first.
add_test(NAME roomex_test_tmp COMMAND ${CMAKE_COMMAND} -E make_directory ${ROOMEX_TEST_TMPDIR})
set_tests_properties(roomex_test_tmp PROPERTIES FIXTURES_SETUP roomex_test_tmp)

# One test executable per folder of the source tree.
roomex_test(roomex_stages_test
  SOURCES stages/synthetic.cc stages/slice_test.cc stages/vectorize_test.cc
          stages/polygon_test.cc stages/grid_plan_test.cc stages/nbv2d_test.cc
          stages/rooms_test.cc stages/voxel_test.cc stages/nbv3d_test.cc
          stages/dense_test.cc stages/room_entry_test.cc stages/grid_rooms_test.cc
          stages/register_test.cc
  DEPS roomex_stages roomex_octomap)
# io/: one executable per sub-folder, each linking only its own library.
roomex_test(roomex_io_formats_test
  SOURCES stages/synthetic.cc io/formats/pcd_test.cc io/formats/ply_test.cc
          io/formats/poses_test.cc io/formats/sequence_test.cc
          io/formats/model_export_test.cc io/formats/octomap_export_test.cc
          io/formats/atomic_file_test.cc io/formats/dense_tiles_test.cc
  DEPS roomex_io_formats roomex_octomap)
roomex_test(roomex_io_config_test
  SOURCES io/config/config_test.cc
  DEPS roomex_io_config)
roomex_test(roomex_io_report_test
  SOURCES io/report/run_folder_test.cc io/report/run_folder_readback_test.cc io/report/chart_test.cc
  DEPS roomex_io_report roomex_io_formats)
roomex_test(roomex_io_net_test
  SOURCES io/net/frame_test.cc io/net/messages_test.cc io/net/journal_test.cc
          io/net/socket_test.cc
  DEPS roomex_io_net)
roomex_test(roomex_io_drivers_test
  SOURCES io/drivers/velodyne_test.cc
  DEPS roomex_io_drivers)
roomex_test(roomex_sim_test
  SOURCES sim/world_test.cc sim/scanner_test.cc sim/robot_test.cc sim/room_score_test.cc
          sim/coverage_test.cc sim/world_generator_test.cc sim/odometry_test.cc sim/world_octomap_test.cc
          sim/register_office_test.cc
  DEPS roomex_sim roomex_octomap)
roomex_test(roomex_pipeline_test
  SOURCES stages/synthetic.cc pipeline/explorer_test.cc
  DEPS roomex_pipeline)
roomex_test(roomex_apps_test
  SOURCES apps/explore_test.cc apps/explore_end_test.cc apps/process_test.cc apps/serve_test.cc apps/feed_test.cc apps/flags_test.cc
          apps/bench_scale_test.cc
  DEPS roomex_app)
# The serve/feed tests start the program itself (kill -9 and restart a server).
target_compile_definitions(roomex_apps_test PRIVATE ROOMEX_BINARY="$<TARGET_FILE:roomex>")
add_dependencies(roomex_apps_test roomex)

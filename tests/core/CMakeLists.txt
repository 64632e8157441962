tracklab_add_gtests(LIBS tracklab_core
  TESTS core_angle_test core_csv_test core_format_test core_folder_lock_test core_atomic_file_test
        core_yaml_keys_test)
target_link_libraries(core_yaml_keys_test PRIVATE yaml-cpp)  # parses the texts it checks

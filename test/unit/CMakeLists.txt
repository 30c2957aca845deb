add_executable(test_forward test_forward.cpp)
target_link_libraries(test_forward PRIVATE parakin::core parakin_warnings GTest::gtest_main)
gtest_discover_tests(test_forward)

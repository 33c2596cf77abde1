# Other DDS implementations next to armada's services (label external): Fast DDS 2.9 with
# dds.representation: xcdr1 (fastdds/). The unit tests of the XCDR1 representation itself are
# in tests/dds (armada_xcdr1_tests, labels unit and external).
add_subdirectory(fastdds)

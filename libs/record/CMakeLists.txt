# armada_record: the project's own MCAP writer and reader (https://mcap.dev/spec).
# Depends only on the standard library, libzstd and liblz4; knows nothing of DDS.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

add_library(armada_record STATIC src/crc32.cpp src/compression.cpp src/writer.cpp src/reader.cpp)
target_include_directories(armada_record PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_record PRIVATE PkgConfig::ZSTD PkgConfig::LZ4 armada_warnings)

// libFuzzer target: the MCAP reader (libs/record) on arbitrary bytes. Findings: a crash
// or sanitizer report, or an exception other than the documented std::runtime_error
// (a bad_alloc from a length field, a length_error, ...).
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>
#include <typeinfo>

#include "armada/record/mcap.hpp"

namespace {

/// The reader takes a path: one in-memory file, rewritten for every input.
const std::string& input_path() {
  static const std::string path = [] {
    const int fd = memfd_create("mcap_fuzz", 0);
    if (fd < 0) {
      std::perror("memfd_create");
      std::abort();
    }
    return "/proc/self/fd/" + std::to_string(fd);
  }();
  return path;
}

int input_fd() { return std::stoi(input_path().substr(sizeof("/proc/self/fd/") - 1)); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = input_fd();
  if (ftruncate(fd, 0) != 0 || pwrite(fd, data, size, 0) != static_cast<ssize_t>(size)) {
    std::perror("mcap_fuzz: writing the input");
    std::abort();
  }
  try {
    armada::record::mcap_reader r(input_path());
    std::uint64_t sum = 0;
    // Touch every byte the reader hands out: a view past its buffer is an ASan report.
    const auto res = r.for_each_message([&](const armada::record::message_view& m) {
      sum += m.channel ? m.channel->topic.size() : 0;
      for (std::byte b : m.data) sum += std::to_integer<unsigned>(b);
    });
    for (const auto& [id, s] : r.schemas()) sum += id + s.data.size();
    for (const auto& [name, values] : r.metadata()) sum += name.size() + values.size();
    for (const auto& [name, body] : r.attachments()) sum += name.size() + body.size();
    if (res.messages > 0 && sum == 0xFFFFFFFFFFFFFFFFull) std::abort();  // keeps `sum` alive
  } catch (const std::runtime_error&) {
    // documented: a file that cannot be read, with its path and offset
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcap_fuzz: undocumented exception %s: %s\n", typeid(e).name(), e.what());
    std::abort();
  }
  return 0;
}

// armada_report_demo OUT.html [--followers N] [--duration S] [--rate HZ] [--seed K]
// Writes a report of synthetic data (the paper's leader, converging followers, one diverging
// follower, QoS events with hostile strings) so that a browser test can open it.
#include "armada/report/report.hpp"

#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: " << argv[0] << " OUT.html [--followers N] [--duration S] [--rate HZ] [--seed K]\n";
    return 2;
  }
  armada::report::synthetic_options o;
  std::string out;
  try {
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument("missing value after " + a);
        return argv[++i];
      };
      if (a == "--followers") o.followers = std::stoi(value());
      else if (a == "--duration") o.duration = std::stod(value());
      else if (a == "--rate") o.rate = std::stod(value());
      else if (a == "--seed") o.seed = std::stoull(value());
      else if (a == "--no-divergence") o.diverge_last = false;
      else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown option " + a);
      else out = a;
    }
    if (out.empty()) throw std::invalid_argument("no output path");
    armada::report::write_html_file(armada::report::synthetic_report(o), out);
  } catch (const std::exception& e) {
    std::cerr << "armada_report_demo: " << e.what() << "\n";
    return 1;
  }
  std::cout << out << "\n";
  return 0;
}

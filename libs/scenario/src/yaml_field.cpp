#include "yaml_field.hpp"

namespace armada::scenario_parse {

std::string location(const std::string& file, const YAML::Mark& m) {
  std::ostringstream os;
  os << file << ':' << (m.line >= 0 ? m.line + 1 : 1) << ':' << (m.column >= 0 ? m.column + 1 : 1);
  return os.str();
}

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

void check_expansion(const YAML::Node& root, const std::string& text, const std::string& file) {
  const std::int64_t budget = limits::yaml_node_budget_floor + limits::yaml_nodes_per_byte * static_cast<std::int64_t>(text.size());
  struct entry {
    YAML::Node node;
    std::size_t depth;
    std::string label;
  };
  // Visits the tree under `top` (path `top_path`); returns the visits left, or fails at
  // the node where the budget ran out. Each node is charged when it is put on the stack,
  // not when it is visited: so the stack itself never holds more than the budget (a
  // self-referencing alias, `m: &m {a: *m, ...}`, made it grow by the node's width per
  // level before: 17 entries per level, seconds under a sanitizer).
  auto walk = [&](const YAML::Node& top, const std::string& top_path, std::int64_t left, std::int64_t cost) {
    std::vector<std::string> path;
    auto over = [&](const YAML::Node& n, const std::string& label) {
      std::string p;
      for (const std::string& x : path) p += x;
      p += label;
      if (p.size() > 160) p = p.substr(0, 100) + " ... " + p.substr(p.size() - 50);  // (a cycle's path is endless)
      field(n, p, &file)
          .fail("the document expands to more than " + std::to_string(budget) +
                " YAML nodes (aliases followed, follower_defaults counted once per follower); at most " +
                std::to_string(limits::yaml_node_budget_floor) + " + " + std::to_string(limits::yaml_nodes_per_byte) +
                " per byte of the file are allowed");
    };
    left -= cost;
    if (left < 0) over(top, top_path);
    std::vector<entry> todo{{top, 0, top_path}};
    auto push = [&](entry e) {
      left -= cost;
      if (left < 0) over(e.node, e.label);
      todo.push_back(std::move(e));
    };
    while (!todo.empty()) {
      entry e = std::move(todo.back());
      todo.pop_back();
      path.resize(e.depth);
      path.push_back(std::move(e.label));
      if (e.node.IsMap()) {
        for (const auto& kv : e.node) {
          std::string label = path.size() == 1 && path[0].empty() ? "" : ".";
          label.append(kv.first.IsScalar() ? kv.first.Scalar() : std::string("?"));
          push({kv.first, e.depth + 1, label});
          push({kv.second, e.depth + 1, std::move(label)});
        }
      } else if (e.node.IsSequence()) {
        for (std::size_t i = 0; i < e.node.size(); ++i) {
          std::string label = std::to_string(i);  // (not "[" + ... + "]": GCC 12's -Wrestrict false positive)
          label.insert(label.begin(), '[');
          label.push_back(']');
          push({e.node[i], e.depth + 1, std::move(label)});
        }
      }
    }
    return left;
  };
  std::int64_t left = walk(root, "", budget, 1);
  if (root.IsMap()) {
    const YAML::Node d = root["follower_defaults"], f = root["followers"];
    if (d.IsDefined() && f.IsDefined() && f.IsSequence() && f.size() > 0)
      walk(d, "follower_defaults", left, static_cast<std::int64_t>(std::min<std::size_t>(f.size(), static_cast<std::size_t>(budget))));
  }
}

bool within(const YAML::Node& root, const YAML::Node& n) {
  std::vector<YAML::Node> todo{root};
  for (std::size_t visited = 0; !todo.empty() && visited < 100000; ++visited) {
    const YAML::Node x = todo.back();
    todo.pop_back();
    if (x.is(n)) return true;
    if (x.IsSequence())
      for (const auto& e : x) todo.push_back(e);
    else if (x.IsMap())
      for (const auto& kv : x) {
        todo.push_back(kv.first);
        todo.push_back(kv.second);
      }
  }
  return false;
}

}  // namespace armada::scenario_parse

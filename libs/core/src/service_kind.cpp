#include "armada/service_kind.hpp"

#include <charconv>

namespace armada {

std::string to_string(service_id s) {
  std::string n(s.info().name);
  if (s.info().indexed) {  // (appended piecewise: GCC 12's -Wrestrict false positive on "-" + ...)
    n += '-';
    n += std::to_string(s.index);
  }
  return n;
}

std::optional<service_kind> parse_service_kind(std::string_view name) {
  for (const service_kind_row& r : service_kinds)
    if (r.name == name) return r.kind;
  return std::nullopt;
}

std::optional<service_id> parse_service_id(std::string_view name) {
  const auto dash = name.find('-');
  const auto kind = parse_service_kind(name.substr(0, dash));
  if (!kind) return std::nullopt;
  if (!row(*kind).indexed) return dash == std::string_view::npos ? std::optional<service_id>(service_id{*kind, 0}) : std::nullopt;
  if (dash == std::string_view::npos) return std::nullopt;
  const std::string_view digits = name.substr(dash + 1);
  int i = 0;
  const auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), i);
  if (digits.empty() || digits[0] == '0' || ec != std::errc() || p != digits.data() + digits.size() || i < 1) return std::nullopt;
  return service_id{*kind, i};
}

std::vector<service_id> services_of_run(int n_followers) {
  std::vector<service_id> v;
  for (const service_kind_row& r : service_kinds)  // the ones of every run first, the leader last
    if (!r.indexed && r.kind != service_kind::leader) v.push_back({r.kind, 0});
  for (int i = 1; i <= n_followers; ++i)
    for (const service_kind_row& r : service_kinds)
      if (r.indexed) v.push_back({r.kind, i});
  v.push_back({service_kind::leader, 0});
  return v;
}

std::vector<std::string> service_names(int n_followers) {
  std::vector<std::string> v;
  for (const service_id& s : services_of_run(n_followers)) v.push_back(to_string(s));
  return v;
}

std::string service_list_text(int n_followers) {
  std::string t;
  for (const service_kind_row& r : service_kinds) {
    if (!t.empty()) t += ", ";
    t.append(r.name);
    if (r.indexed) {
      t.append("-1..");
      t.append(r.name);
      t += '-';
      t += std::to_string(n_followers);
    }
  }
  return t;
}

std::string sender_name(std::uint32_t sender) {
  for (const service_kind_row& r : service_kinds)
    if (!r.indexed && r.sender_id == sender) return std::string(r.name);
  if (sender == orchestrator_sender) return std::string(orchestrator_name);
  if (sender > 0 && sender < row(service_kind::topology).sender_id) return "robot " + std::to_string(sender);
  return "service " + std::to_string(sender);
}

std::string service_forms_text() {
  std::string t;
  for (std::size_t k = 0; k < service_kinds.size(); ++k) {
    const service_kind_row& r = service_kinds[k];
    t += k == 0 ? "" : k + 1 == service_kinds.size() ? " or " : ", ";
    t.append(r.name);
    if (r.indexed) t.append("-<i>");
  }
  return t;
}

}  // namespace armada

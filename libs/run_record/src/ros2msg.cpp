#include "mppi/run_record/ros2msg.hpp"

#include <set>
#include <sstream>
#include <vector>

namespace mppi::run_record {

namespace {

bool primitive(const std::string& t) {
  static const std::set<std::string> p = {"bool", "byte", "char", "int8", "uint8", "int16", "uint16", "int32",
                                          "uint32", "int64", "uint64", "float32", "float64", "string", "wstring"};
  return p.count(t) > 0;
}

/// The complex field types of a .msg text, as "pkg/msg/Name", in order of appearance.
std::vector<std::string> dependencies(const std::string& text, const std::string& package) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::string type, name;
    if (!(words >> type >> name)) continue;
    if (name.find('=') != std::string::npos || line.find('=') != std::string::npos) {
      // A constant ("int32 X=1"), or a field with a default value of a primitive type.
      if (primitive(type.substr(0, type.find_first_of("[<")))) continue;
    }
    type = type.substr(0, type.find_first_of("[<"));  // arrays, bounded strings
    if (primitive(type)) continue;
    std::string full;
    const auto slash = type.find('/');
    if (slash == std::string::npos) full = type == "Header" ? "std_msgs/msg/Header" : package + "/msg/" + type;
    else if (type.find("/msg/") != std::string::npos) full = type;
    else full = type.substr(0, slash) + "/msg/" + type.substr(slash + 1);
    out.push_back(full);
  }
  return out;
}

}  // namespace

std::string ros2msg_schema(const std::string& type, std::string* error) {
  const auto& texts = ros2msg_texts();
  std::string out;
  std::set<std::string> seen{type};
  std::vector<std::string> todo{type};
  bool first = true;
  while (!todo.empty()) {
    const std::string t = todo.front();
    todo.erase(todo.begin());
    const auto it = texts.find(t);
    if (it == texts.end()) {
      if (error) *error = "no message definition for '" + t + "' (idl/ros2msg/" + t + ".msg)";
      return "";
    }
    if (!first) {
      const auto p = t.find("/msg/");
      out += "\n" + std::string(80, '=') + "\nMSG: " + t.substr(0, p) + "/" + t.substr(p + 5) + "\n";
    }
    first = false;
    out += it->second;
    const std::string package = t.substr(0, t.find('/'));
    for (const auto& d : dependencies(it->second, package))
      if (seen.insert(d).second) todo.push_back(d);
  }
  return out;
}

}  // namespace mppi::run_record

#include "gptpolicy/protocol/catalog.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/protocol/schema.hpp"

namespace gptpolicy::protocol {
namespace {

using nlohmann::json;

json read_json_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("tool catalog: cannot open " + path.string());
  json j = json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw std::runtime_error("tool catalog: " + path.string() + " is not JSON");
  return j;
}

}  // namespace

std::string_view to_string(Embodiment e) { return e == Embodiment::single ? "single" : "bimanual"; }

Embodiment embodiment_from_string(std::string_view s) {
  if (s == "bimanual") return Embodiment::bimanual;
  if (s == "single") return Embodiment::single;
  throw std::invalid_argument("embodiment must be bimanual or single, got \"" + std::string(s) +
                              "\"");
}

const std::vector<std::string>& arm_names(Embodiment e) {
  static const std::vector<std::string> bimanual = {"left", "right"};
  static const std::vector<std::string> single = {"arm"};
  return e == Embodiment::single ? single : bimanual;
}

namespace {

// The names of an index's list ("tools" or "optional"); throws naming the file.
std::vector<std::string> index_names(const json& index, const char* key,
                                     const std::filesystem::path& index_path) {
  std::vector<std::string> names;
  if (!index.is_object() || !index.contains(key)) return names;
  if (!index[key].is_array())
    throw std::runtime_error("tool catalog: " + index_path.string() + ": \"" + key +
                             "\" must be an array");
  for (const auto& entry : index[key]) {
    if (!entry.is_string())
      throw std::runtime_error("tool catalog: " + index_path.string() + ": " + key +
                               " must be names, got " + entry.dump());
    names.push_back(entry.get<std::string>());
  }
  return names;
}

}  // namespace

std::vector<std::string> ToolCatalog::builtin_optional() {
  const auto index_path = asset_dir() / "tools" / "catalog.json";
  return index_names(read_json_file(index_path), "optional", index_path);
}

std::vector<std::string> ToolCatalog::builtin_embodiment_tools() {
  const auto index_path = asset_dir() / "tools" / "catalog.json";
  const json index = read_json_file(index_path);
  return index.contains("embodiment") ? index_names(index, "embodiment", index_path)
                                      : std::vector<std::string>{};
}

ToolCatalog ToolCatalog::load(const std::filesystem::path& dir, Embodiment embodiment,
                              const std::vector<std::string>& optional) {
  const auto index_path = dir / "catalog.json";
  const json index = read_json_file(index_path);
  const json defs_file = read_json_file(dir / "defs.json");
  const json defs =
      defs_file.is_object() && defs_file.contains("$defs") ? defs_file["$defs"] : json::object();
  if (!defs.is_object())
    throw std::runtime_error("tool catalog: " + (dir / "defs.json").string() +
                             ": \"$defs\" must be an object");
  // Shared pieces are checked on their own first, so a typo there names defs.json.
  for (const auto& [def_name, def] : defs.items()) {
    const std::string where = "tool catalog: " + (dir / "defs.json").string();
    std::optional<std::string> problem;
    try {
      problem = check_schema(resolve_refs(def, defs), "$defs." + def_name);
    } catch (const std::exception& e) {
      problem = "$defs." + def_name + ": " + e.what();
    }
    if (problem) throw std::runtime_error(where + ": " + *problem);
  }
  if (!index.is_object() || !index.contains("tools") || !index["tools"].is_array())
    throw std::runtime_error("tool catalog: " + index_path.string() + " needs a \"tools\" array");
  ToolCatalog catalog;
  catalog.embodiment_ = embodiment;
  const std::string key(to_string(embodiment));
  std::vector<std::string> names = index_names(index, "tools", index_path);
  std::vector<std::string> allowed = index_names(index, "optional", index_path);
  if (index.contains("embodiment"))
    for (auto& n : index_names(index, "embodiment", index_path)) allowed.push_back(std::move(n));
  for (const auto& name : optional) {
    if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw std::runtime_error("tool catalog: \"" + name + "\" is not an optional or embodiment tool (" +
                               (list.empty() ? "there are none" : "optional: " + list) + ")");
    }
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  }
  for (const std::string& name : names) {
    const auto path = dir / (name + ".json");
    const std::string where = "tool catalog: " + path.string() + " (tool " + name + ")";
    const json tool = read_json_file(path);
    if (!tool.is_object() || !tool.contains("name") || tool["name"] != name)
      throw std::runtime_error(where + " must have \"name\": \"" + name + "\"");
    if (tool.contains("description") && !tool["description"].is_string())
      throw std::runtime_error(where + ": \"description\" must be a string");
    if (!tool.contains("parameters") || !tool["parameters"].is_object())
      throw std::runtime_error(where + " needs a \"parameters\" object");
    const json& params = tool["parameters"];
    json schema = params.contains(key) ? params[key] : json();
    // A string names the embodiment whose schema is shared ("single": "bimanual").
    if (schema.is_string()) {
      const std::string shared = schema.get<std::string>();
      schema = params.contains(shared) ? params[shared] : json();
    }
    if (!schema.is_object()) throw std::runtime_error(where + " has no parameters for " + key);
    try {
      schema = resolve_refs(schema, defs);
    } catch (const std::exception& e) {
      throw std::runtime_error(where + ": " + e.what());
    }
    if (auto problem = check_schema(schema, "parameters." + key))
      throw std::runtime_error(where + ": " + *problem);
    const std::string description =
        tool.contains("description") ? tool["description"].get<std::string>() : "";
    catalog.tools_.push_back({name, description, std::move(schema)});
  }
  return catalog;
}

const ToolCatalog& ToolCatalog::builtin(Embodiment embodiment,
                                        const std::vector<std::string>& optional) {
  static std::mutex mutex;
  static std::map<std::pair<Embodiment, std::vector<std::string>>, std::unique_ptr<ToolCatalog>>
      cache;
  std::lock_guard lock(mutex);
  auto& slot = cache[{embodiment, optional}];
  if (!slot)
    slot = std::make_unique<ToolCatalog>(load(asset_dir() / "tools", embodiment, optional));
  return *slot;
}

const ToolSpec* ToolCatalog::find(std::string_view name) const {
  for (const auto& t : tools_)
    if (t.name == name) return &t;
  return nullptr;
}

std::vector<std::string> ToolCatalog::names() const {
  std::vector<std::string> out;
  for (const auto& t : tools_) out.push_back(t.name);
  return out;
}

json ToolCatalog::to_json() const {
  json out = json::array();
  for (const auto& t : tools_)
    out.push_back({{"name", t.name},
                   {"description", t.description},
                   {"parameters", strip_extensions(t.parameters)}});
  return out;
}

}  // namespace gptpolicy::protocol

// The tool catalog: JSON Schemas loaded from assets/tools/, one set per embodiment.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace gptpolicy::protocol {

//! Bimanual rigs address arms as "left"/"right"; single-arm rigs have one unnamed arm.
enum class Embodiment { bimanual, single };

std::string_view to_string(Embodiment e);
//! Parses "bimanual" or "single"; throws std::invalid_argument otherwise.
Embodiment embodiment_from_string(std::string_view s);
//! Arm names in slot order: {"left", "right"} or {"arm"}.
const std::vector<std::string>& arm_names(Embodiment e);

struct ToolSpec {
  std::string name;
  std::string description;
  nlohmann::json parameters;  //!< resolved schema, with gptpolicy's x- keys
};

class ToolCatalog {
 public:
  //! Reads dir/catalog.json, dir/defs.json and one file per tool: the "tools" in order, then
  //! the named ones of its "optional" list (the `wait` tool). Throws std::runtime_error with
  //! the file and problem when the catalog is broken or a name is not an optional tool.
  static ToolCatalog load(const std::filesystem::path& dir, Embodiment embodiment,
                          const std::vector<std::string>& optional = {});
  //! load(asset_dir() / "tools", embodiment, optional), cached per embodiment and names.
  static const ToolCatalog& builtin(Embodiment embodiment,
                                    const std::vector<std::string>& optional = {});
  //! The "optional" names of asset_dir() / "tools" / catalog.json (what --tools may add).
  static std::vector<std::string> builtin_optional();
  //! The "embodiment" names of the same file: tools only a profile's "tools" list adds
  //! (move_base, turn_head, move_waist); load() accepts them among the optional names.
  static std::vector<std::string> builtin_embodiment_tools();

  Embodiment embodiment() const { return embodiment_; }
  const std::vector<ToolSpec>& tools() const { return tools_; }
  //! nullptr when no tool has that name.
  const ToolSpec* find(std::string_view name) const;
  std::vector<std::string> names() const;
  //! [{name, description, parameters}] with x- keys stripped: what providers send.
  nlohmann::json to_json() const;

 private:
  Embodiment embodiment_ = Embodiment::bimanual;
  std::vector<ToolSpec> tools_;
};

}  // namespace gptpolicy::protocol

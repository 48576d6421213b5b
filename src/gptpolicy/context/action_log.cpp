#include "gptpolicy/context/action_log.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "gptpolicy/bounded_read.hpp"
#include "gptpolicy/context/action_encoding.hpp"

namespace gptpolicy::context {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

//! Rows beyond this are refused (about 5.5 h at 100 Hz).
constexpr std::size_t kMaxActionLogRows = 2'000'000;
//! A gripper command differing by more than this from the previous one is a change.
constexpr double kGripperChangeEps = 1e-6;
//! Target speeds above these are motion; a stop is motion followed by rest held for kStopHoldS.
constexpr double kMovingSpeedMps = 0.01, kMovingSpeedRadps = 0.05, kStopHoldS = 0.2;

const char* const kArms[] = {"left", "right"};

[[noreturn]] void fail(const fs::path& file, const std::string& field, const std::string& why) {
  throw DemoError(file, field, why);
}

std::string line_field(int line, const std::string& what) {
  return "line " + std::to_string(line) + ": " + what;
}

// The six recorded channels of an arm, for arity and drop-out checks.
enum class Channel {
  joint_measured,
  joint_target,
  eef_measured,
  eef_target,
  gripper_command,
  gripper_measured
};
constexpr Channel kChannels[] = {Channel::joint_measured,  Channel::joint_target,
                                 Channel::eef_measured,    Channel::eef_target,
                                 Channel::gripper_command, Channel::gripper_measured};

const char* channel_name(Channel c) {
  switch (c) {
    case Channel::joint_measured:
      return "joint_measured_rad";
    case Channel::joint_target:
      return "joint_target_rad";
    case Channel::eef_measured:
      return "eef_measured_xyz_xyzw";
    case Channel::eef_target:
      return "eef_target_xyz_xyzw";
    case Channel::gripper_command:
      return "gripper_command";
    case Channel::gripper_measured:
      return "gripper_measured";
  }
  return "";
}

bool present(const ArmRecord& a, Channel c) {
  switch (c) {
    case Channel::joint_measured:
      return a.joint_measured_rad.has_value();
    case Channel::joint_target:
      return a.joint_target_rad.has_value();
    case Channel::eef_measured:
      return a.eef_measured_xyz_xyzw.has_value();
    case Channel::eef_target:
      return a.eef_target_xyz_xyzw.has_value();
    case Channel::gripper_command:
      return a.gripper_command.has_value();
    case Channel::gripper_measured:
      return a.gripper_measured.has_value();
  }
  return false;
}

// Rows of the log and samples of a segment alike: anything with per-arm records.
template <class Row>
bool present(const Row& row, const std::string& arm, Channel c) {
  const auto it = row.arms.find(arm);
  return it != row.arms.end() && present(it->second, c);
}

// Checks a row against the rows before it and appends it: times strictly increasing without
// long gaps, joint vectors of one length per channel.
class RowCollector {
 public:
  explicit RowCollector(ActionLog& log) : log_(log) {}

  void add(ActionLogRow row, int line) {
    const fs::path& file = log_.file;
    if (log_.rows.size() >= kMaxActionLogRows)
      fail(file, line_field(line, "t_s"),
           "more than " + std::to_string(kMaxActionLogRows) + " rows");
    if (!log_.rows.empty()) {
      const double prev = log_.rows.back().t_s;
      const int prev_line = lines_.back();
      std::ostringstream why;
      why.precision(9);
      if (row.t_s == prev) {
        why << "duplicate timestamp " << row.t_s << " (line " << prev_line << " has the same)";
        fail(file, line_field(line, "t_s"), why.str());
      }
      if (row.t_s < prev) {
        why << "timestamp goes back: " << row.t_s << " after " << prev << " on line " << prev_line;
        fail(file, line_field(line, "t_s"), why.str());
      }
      if (row.t_s - prev > kMaxActionLogGapS) {
        why << "gap of " << row.t_s - prev << " s after line " << prev_line << " (at most "
            << kMaxActionLogGapS << " s between rows)";
        fail(file, line_field(line, "t_s"), why.str());
      }
    }
    for (const auto& [arm, rec] : row.arms) {
      check_joints(arm, "joint_measured_rad", rec.joint_measured_rad, line);
      check_joints(arm, "joint_target_rad", rec.joint_target_rad, line);
    }
    log_.rows.push_back(std::move(row));
    lines_.push_back(line);
  }

  // Warnings for channels that go missing after being recorded (drop-outs).
  void finish() {
    if (log_.rows.empty()) fail(log_.file, "(file)", "no rows");
    for (const char* arm : kArms) {
      for (const Channel c : kChannels) {
        const std::size_t n = log_.rows.size(), none = n + 1;
        bool seen = false;
        std::size_t gap_start = none;  // first row of the current gap, none outside a gap
        for (std::size_t i = 0; i < n; ++i) {
          const bool here = present(log_.rows[i], arm, c);
          if (here && gap_start != none) {
            warn(arm, c, gap_start, i);
            gap_start = none;
          }
          if (!here && seen && gap_start == none) gap_start = i;
          seen = seen || here;
        }
        if (gap_start != none) warn(arm, c, gap_start, n);
      }
    }
  }

 private:
  void check_joints(const std::string& arm, const std::string& channel,
                    const std::optional<std::vector<double>>& joints, int line) {
    if (!joints) return;
    const std::string key = arm + "." + channel;
    const auto [it, inserted] = joint_counts_.emplace(key, joints->size());
    if (!inserted && it->second != joints->size())
      fail(log_.file, line_field(line, key),
           "wrong arity: " + std::to_string(joints->size()) + " joints, earlier rows have " +
               std::to_string(it->second));
  }

  void warn(const std::string& arm, Channel c, std::size_t from, std::size_t to) {
    std::ostringstream w;
    w << arm << "." << channel_name(c) << " missing on lines " << lines_[from] << "-"
      << (to < lines_.size() ? lines_[to] - 1 : lines_.back())
      << (to < lines_.size() ? " (a drop-out)" : " (to the end)");
    log_.warnings.push_back(w.str());
  }

  ActionLog& log_;
  std::vector<int> lines_;
  std::map<std::string, std::size_t> joint_counts_;
};

std::vector<std::string_view> split_lines(const std::string& text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    if (end == text.size()) break;
    start = end + 1;
  }
  return lines;
}

bool blank(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c == ' ' || c == '\t'; });
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// ---- JSONL ----

ActionLogRow parse_jsonl_row(std::string_view text, int line, std::size_t index,
                             const fs::path& file) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    fail(file, line_field(line, "column " + std::to_string(e.byte)), "not valid JSON");
  } catch (const json::exception&) {
    fail(file, line_field(line, "(row)"), "a number out of range");
  }
  if (!j.is_object())
    fail(file, line_field(line, "(row)"), std::string("expected an object, got ") + j.type_name());
  ActionLogRow row;
  bool has_t = false;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    const json& v = *it;
    if (key == "t_s") {
      if (!v.is_number())
        fail(file, line_field(line, "t_s"), std::string("expected a number, got ") + v.type_name());
      row.t_s = v.get<double>();
      if (!std::isfinite(row.t_s)) fail(file, line_field(line, "t_s"), "not a finite number");
      has_t = true;
    } else if (key == "control_sample_index") {
      if (v.is_null()) continue;
      if (!v.is_number_integer() ||
          (v.is_number_unsigned() && v.get<std::uint64_t>() > 1ull << 62) ||
          (!v.is_number_unsigned() && v.get<long long>() < 0))
        fail(file, line_field(line, key), "expected a non-negative integer");
      row.control_sample_index = static_cast<long>(v.get<long long>());
      continue;
    } else if (key == "left" || key == "right") {
      if (v.is_null()) continue;
      ArmRecord arm = parse_arm_record(v, file, line_field(line, key));
      if (arm.command_from_top_capture_s || arm.state_from_top_capture_s)
        fail(file, line_field(line, key), "capture offsets are not action log fields");
      row.arms[key] = std::move(arm);
    } else {
      fail(file, line_field(line, key), "unknown field");
    }
  }
  if (!has_t) fail(file, line_field(line, "t_s"), "missing");
  if (j.find("control_sample_index") == j.end() || j["control_sample_index"].is_null())
    row.control_sample_index = static_cast<long>(index);
  return row;
}

// ---- CSV ----

const char* const kPoseSuffix[] = {"x", "y", "z", "qx", "qy", "qz", "qw"};

struct CsvColumn {
  enum class Kind { t_s, index, joint, pose, gripper } kind = Kind::t_s;
  std::string name, arm;
  Channel channel = Channel::joint_target;
  std::size_t element = 0;
};

std::optional<CsvColumn> csv_column(const std::string& name) {
  CsvColumn c;
  c.name = name;
  if (name == "t_s") return c;
  if (name == "control_sample_index") {
    c.kind = CsvColumn::Kind::index;
    return c;
  }
  for (const char* arm : kArms) {
    const std::string prefix = std::string(arm) + "_";
    if (name.rfind(prefix, 0) != 0) continue;
    c.arm = arm;
    const std::string rest = name.substr(prefix.size());
    for (const auto& [stem, channel] : {std::pair{"joint_measured_rad_", Channel::joint_measured},
                                        std::pair{"joint_target_rad_", Channel::joint_target}}) {
      const std::string s = stem;
      if (rest.rfind(s, 0) != 0) continue;
      const std::string digits = rest.substr(s.size());
      if (digits.empty() || digits.size() > 2 ||
          !std::all_of(digits.begin(), digits.end(),
                       [](char ch) { return ch >= '0' && ch <= '9'; }))
        return std::nullopt;
      c.kind = CsvColumn::Kind::joint;
      c.channel = channel;
      c.element = static_cast<std::size_t>(std::stoi(digits));
      if (c.element >= kMaxArmJoints || (digits.size() == 2 && digits[0] == '0'))
        return std::nullopt;
      return c;
    }
    for (const auto& [stem, channel] : {std::pair{"eef_measured_", Channel::eef_measured},
                                        std::pair{"eef_target_", Channel::eef_target}}) {
      const std::string s = stem;
      if (rest.rfind(s, 0) != 0) continue;
      for (std::size_t i = 0; i < 7; ++i)
        if (rest.substr(s.size()) == kPoseSuffix[i]) {
          c.kind = CsvColumn::Kind::pose;
          c.channel = channel;
          c.element = i;
          return c;
        }
      return std::nullopt;
    }
    if (rest == "gripper_command" || rest == "gripper_measured") {
      c.kind = CsvColumn::Kind::gripper;
      c.channel = rest == "gripper_command" ? Channel::gripper_command : Channel::gripper_measured;
      return c;
    }
  }
  return std::nullopt;
}

std::vector<std::string_view> split_cells(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      cells.push_back(trim(line.substr(start)));
      return cells;
    }
    cells.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

// A cell: empty or "null" is missing; otherwise a finite decimal number, nothing else.
std::optional<double> csv_number(std::string_view cell, const fs::path& file,
                                 const std::string& field) {
  if (cell.empty() || cell == "null") return std::nullopt;
  const std::string s(cell);
  const char first = s[0];
  if (!(first == '-' || first == '+' || first == '.' || (first >= '0' && first <= '9')))
    fail(file, field, "'" + s + "' is not a number");
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) fail(file, field, "'" + s + "' is not a number");
  if (!std::isfinite(v) || errno == ERANGE) fail(file, field, "'" + s + "' is not a finite number");
  return v;
}

}  // namespace

ActionLog parse_action_log_jsonl(const std::string& text, const fs::path& file) {
  ActionLog log;
  log.file = file;
  RowCollector rows(log);
  const auto lines = split_lines(text);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (blank(lines[i])) continue;
    const int line = static_cast<int>(i + 1);
    rows.add(parse_jsonl_row(lines[i], line, log.rows.size(), file), line);
  }
  rows.finish();
  return log;
}

ActionLog parse_action_log_csv(const std::string& text, const fs::path& file) {
  ActionLog log;
  log.file = file;
  RowCollector rows(log);
  auto lines = split_lines(text);
  std::size_t first = 0;
  while (first < lines.size() && blank(lines[first])) ++first;
  if (first == lines.size()) fail(file, "(file)", "no header line");
  std::string_view header = lines[first];
  if (header.substr(0, 3) == "\xEF\xBB\xBF") header.remove_prefix(3);
  const int header_line = static_cast<int>(first + 1);
  std::vector<CsvColumn> columns;
  std::set<std::string> names;
  std::map<std::string, std::set<std::size_t>> elements;  // "left.joint_target_rad" -> indices
  for (const auto cell : split_cells(header)) {
    const std::string name(cell);
    const std::string where =
        line_field(header_line, (name.empty() ? "(empty)" : name) + " (column " +
                                    std::to_string(columns.size() + 1) + ")");
    const auto column = csv_column(name);
    if (!column) fail(file, where, "unknown column");
    if (!names.insert(name).second) fail(file, where, "column listed twice");
    if (column->kind == CsvColumn::Kind::joint || column->kind == CsvColumn::Kind::pose)
      elements[column->arm + "." + channel_name(column->channel)].insert(column->element);
    columns.push_back(*column);
  }
  if (!names.count("t_s")) fail(file, line_field(header_line, "t_s"), "missing column");
  for (const auto& [key, idx] : elements) {
    const bool pose = key.find("eef_") != std::string::npos;
    if (pose ? idx.size() != 7 : *idx.rbegin() + 1 != idx.size())
      fail(file, line_field(header_line, key),
           pose ? "a pose needs all seven columns x y z qx qy qz qw"
                : "joint columns must be numbered 0 to n-1 without holes");
  }
  for (std::size_t i = first + 1; i < lines.size(); ++i) {
    if (blank(lines[i])) continue;
    const int line = static_cast<int>(i + 1);
    const auto cells = split_cells(lines[i]);
    if (cells.size() != columns.size())
      fail(file, line_field(line, "(row)"),
           "wrong arity: " + std::to_string(cells.size()) + " cells, the header has " +
               std::to_string(columns.size()));
    ActionLogRow row;
    row.control_sample_index = static_cast<long>(log.rows.size());
    // Per channel: the values read and how many cells were empty, to refuse half-filled vectors.
    std::map<std::string, std::pair<std::vector<std::optional<double>>, std::size_t>> vectors;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const CsvColumn& col = columns[c];
      const std::string where =
          line_field(line, col.name + " (column " + std::to_string(c + 1) + ")");
      const auto v = csv_number(cells[c], file, where);
      switch (col.kind) {
        case CsvColumn::Kind::t_s:
          if (!v) fail(file, where, "missing timestamp");
          row.t_s = *v;
          break;
        case CsvColumn::Kind::index:
          if (!v) break;
          if (*v < 0 || *v > 4e18 || std::floor(*v) != *v)
            fail(file, where, "expected a non-negative integer");
          row.control_sample_index = static_cast<long>(*v);
          break;
        case CsvColumn::Kind::gripper:
          if (v) {
            ArmRecord& a = row.arms[col.arm];
            (col.channel == Channel::gripper_command ? a.gripper_command : a.gripper_measured) = v;
          }
          break;
        case CsvColumn::Kind::joint:
        case CsvColumn::Kind::pose: {
          auto& [values, empties] = vectors[col.arm + "." + channel_name(col.channel)];
          const std::size_t n = col.kind == CsvColumn::Kind::pose
                                    ? 7
                                    : elements[col.arm + "." + channel_name(col.channel)].size();
          values.resize(n);
          values[col.element] = v;
          if (!v) ++empties;
          break;
        }
      }
    }
    for (const auto& [key, entry] : vectors) {
      const auto& [values, empties] = entry;
      if (empties == values.size()) continue;
      if (empties != 0)
        fail(file, line_field(line, key), "some values of the vector are empty, others are not");
      const std::string arm = key.substr(0, key.find('.'));
      ArmRecord& a = row.arms[arm];
      std::vector<double> plain;
      for (const auto& v : values) plain.push_back(*v);
      const std::string channel = key.substr(key.find('.') + 1);
      if (channel == "joint_measured_rad") a.joint_measured_rad = plain;
      if (channel == "joint_target_rad") a.joint_target_rad = plain;
      std::array<double, 7> pose{};
      if (plain.size() == 7) std::copy(plain.begin(), plain.end(), pose.begin());
      if (channel == "eef_measured_xyz_xyzw") a.eef_measured_xyz_xyzw = pose;
      if (channel == "eef_target_xyz_xyzw") a.eef_target_xyz_xyzw = pose;
    }
    rows.add(std::move(row), line);
  }
  rows.finish();
  return log;
}

ActionLog load_action_log(const fs::path& file) {
  return load_action_log(file, kMaxActionLogBytes);
}

ActionLog load_action_log(const fs::path& file, std::size_t max_bytes) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext != ".jsonl" && ext != ".csv")
    fail(file, "(file)", "an action log is a .jsonl or .csv file");
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, "(file)", std::string("cannot open: ") + std::strerror(errno));
  const BoundedRead read = read_bounded(in, max_bytes);
  if (read.too_large) fail(file, "(file)", "larger than " + std::to_string(max_bytes) + " bytes");
  if (in.bad()) fail(file, "(file)", "read error");
  return ext == ".csv" ? parse_action_log_csv(read.bytes, file)
                       : parse_action_log_jsonl(read.bytes, file);
}

void save_action_log(const ActionLog& log, const fs::path& file) {
  std::string text;
  for (const auto& row : log.rows) {
    json j = {{"t_s", row.t_s}, {"control_sample_index", row.control_sample_index}};
    for (const auto& [name, arm] : row.arms) {
      json a = to_json(arm);
      a.erase("command_from_top_capture_s");
      a.erase("state_from_top_capture_s");
      j[name] = std::move(a);
    }
    text += j.dump(-1, ' ', false, json::error_handler_t::replace);
    text += '\n';
  }
  write_file_atomic(file, text);
}

namespace {

double quat_angle(const std::array<double, 7>& a, const std::array<double, 7>& b) {
  const double na = std::sqrt(a[3] * a[3] + a[4] * a[4] + a[5] * a[5] + a[6] * a[6]);
  const double nb = std::sqrt(b[3] * b[3] + b[4] * b[4] + b[5] * b[5] + b[6] * b[6]);
  if (na <= 0 || nb <= 0) return 0;
  const double dot = std::abs(a[3] * b[3] + a[4] * b[4] + a[5] * b[5] + a[6] * b[6]) / (na * nb);
  return 2 * std::acos(std::min(1.0, dot));
}

// Whether the arm's target moved between rows i and i + 1 (Cartesian target, else joints).
bool target_moving(const ActionLog& log, std::size_t i, const std::string& arm) {
  const auto a = log.rows[i].arms.find(arm), b = log.rows[i + 1].arms.find(arm);
  if (a == log.rows[i].arms.end() || b == log.rows[i + 1].arms.end()) return false;
  const double dt = log.rows[i + 1].t_s - log.rows[i].t_s;
  if (dt <= 0) return false;
  const auto& pa = a->second.eef_target_xyz_xyzw;
  const auto& pb = b->second.eef_target_xyz_xyzw;
  if (pa && pb) {
    const double d = std::hypot((*pb)[0] - (*pa)[0], (*pb)[1] - (*pa)[1], (*pb)[2] - (*pa)[2]);
    return d / dt > kMovingSpeedMps || quat_angle(*pa, *pb) / dt > kMovingSpeedRadps;
  }
  const auto& ja = a->second.joint_target_rad;
  const auto& jb = b->second.joint_target_rad;
  if (ja && jb && ja->size() == jb->size()) {
    double m = 0;
    for (std::size_t k = 0; k < ja->size(); ++k) m = std::max(m, std::abs((*jb)[k] - (*ja)[k]));
    return m / dt > kMovingSpeedRadps;
  }
  return false;
}

template <class Row>
std::optional<double> gripper_command(const Row& row, const std::string& arm) {
  const auto it = row.arms.find(arm);
  return it == row.arms.end() ? std::nullopt : it->second.gripper_command;
}

// The samples a segment keeps of rows [lo, hi) starting at time start (paper, "State-Action
// Alignment and Sampling"): its endpoints, the first row of every period, and both sides of
// every gripper-command change and of every channel drop-out or return.
template <class Row>
std::set<std::size_t> retained_rows(const std::vector<Row>& rows, std::size_t lo, std::size_t hi,
                                    double start, double period) {
  std::set<std::size_t> keep = {lo, hi - 1};
  double grid = start + period;
  for (std::size_t i = lo; i < hi; ++i) {
    if (rows[i].t_s < grid - 1e-9) continue;
    keep.insert(i);
    grid = start + period * (std::floor((rows[i].t_s - start) / period + 1e-9) + 1);
  }
  for (std::size_t i = lo + 1; i < hi; ++i) {
    for (const char* arm : kArms) {
      const auto c0 = gripper_command(rows[i - 1], arm), c1 = gripper_command(rows[i], arm);
      bool both_sides = c0 && c1 && std::abs(*c1 - *c0) > kGripperChangeEps;
      for (const Channel c : kChannels)
        both_sides = both_sides || present(rows[i - 1], arm, c) != present(rows[i], arm, c);
      if (both_sides) keep.insert({i - 1, i});
    }
  }
  return keep;
}

}  // namespace

std::vector<double> action_event_times(const ActionLog& log) {
  std::vector<double> events;
  const std::size_t n = log.rows.size();
  for (const char* arm : kArms) {
    std::optional<double> last;
    for (std::size_t i = 0; i < n; ++i) {
      const auto c = gripper_command(log.rows[i], arm);
      if (!c) continue;
      if (last && std::abs(*c - *last) > kGripperChangeEps) events.push_back(log.rows[i].t_s);
      last = c;
    }
    for (std::size_t i = 1; i < n; ++i) {
      if (!target_moving(log, i - 1, arm)) continue;
      if (i + 1 < n && target_moving(log, i, arm)) continue;
      bool held = true;
      for (std::size_t j = i; j + 1 < n && log.rows[j].t_s - log.rows[i].t_s < kStopHoldS; ++j)
        held = held && !target_moving(log, j, arm);
      if (held) events.push_back(log.rows[i].t_s);
    }
  }
  std::sort(events.begin(), events.end());
  events.erase(std::unique(events.begin(), events.end()), events.end());
  return events;
}

void align_actions(Demonstration& demo, const ActionLog& log, const AlignmentOptions& options) {
  const double offset = options.log_time_at_video_start;
  const auto& rows = log.rows;
  const auto lower = [&](double t) {
    return static_cast<std::size_t>(
        std::lower_bound(rows.begin(), rows.end(), t,
                         [](const ActionLogRow& r, double v) { return r.t_s < v; }) -
        rows.begin());
  };
  std::set<std::string> log_arms;
  for (const auto& row : rows)
    for (const auto& [name, arm] : row.arms) log_arms.insert(name);
  const std::string top = demo.cameras.empty() ? "top" : demo.cameras.front();
  for (std::size_t k = 0; k < demo.keyframes.size(); ++k) {
    Keyframe& key = demo.keyframes[k];
    key.state.reset();
    key.action.reset();
    key.alignment = nullptr;
    const auto capture_it = key.image_times_s.find(top);
    const double capture_video =
        capture_it != key.image_times_s.end() ? capture_it->second : key.t_s;
    const double capture = capture_video + offset;
    // Nearest row to the top image's capture time.
    std::optional<std::size_t> nearest;
    const std::size_t at = lower(capture);
    if (at < rows.size()) nearest = at;
    if (at > 0 && (!nearest || capture - rows[at - 1].t_s <= rows[at].t_s - capture))
      nearest = at - 1;
    const bool matched =
        nearest && std::abs(rows[*nearest].t_s - capture) <= options.tolerance_s + 1e-12;
    key.alignment = {{"tolerance_s", options.tolerance_s},
                     {"top_camera", top},
                     {"top_capture_t_s", capture_video},
                     {"top_capture_recording_t_s", capture},
                     {"nearest_recording_t_s", nearest ? json(rows[*nearest].t_s) : json(nullptr)},
                     {"offset_s", nearest ? json(rows[*nearest].t_s - capture) : json(nullptr)},
                     {"matched", matched}};
    if (matched) {
      const ActionLogRow& row = rows[*nearest];
      KeyframeState state;
      state.recording_t_s = row.t_s;
      for (const std::string& arm : log_arms) {
        const auto it = row.arms.find(arm);
        ArmRecord measured;  // an arm missing from this row stays null, never zero
        if (it != row.arms.end()) {
          measured.joint_measured_rad = it->second.joint_measured_rad;
          measured.eef_measured_xyz_xyzw = it->second.eef_measured_xyz_xyzw;
          measured.gripper_measured = it->second.gripper_measured;
        }
        measured.state_from_top_capture_s = row.t_s - capture;
        state.arms[arm] = measured;
      }
      key.state = std::move(state);
    }
    if (k + 1 == demo.keyframes.size()) continue;
    // The segment to the next keyframe: recorded rows between the two keyframe times.
    const double a = key.t_s + offset, b = demo.keyframes[k + 1].t_s + offset;
    const std::size_t lo = lower(a - 1e-9), hi = lower(b + 1e-9);
    if (hi <= lo) continue;
    const double period = options.sample_period_s > 0 ? options.sample_period_s : 1.0;
    const std::set<std::size_t> keep = retained_rows(rows, lo, hi, a, period);
    ActionSegment seg;
    seg.next_keyframe = static_cast<int>(k + 1);
    seg.sample_period_s = period;
    seg.samples_before_sampling = static_cast<int>(hi - lo);
    for (const std::size_t i : keep) {
      const ActionLogRow& row = rows[i];
      ActionSample s;
      s.control_sample_index = row.control_sample_index;
      s.t_s = row.t_s - offset;
      s.recording_t_s = row.t_s;
      std::optional<double> from_capture;
      if (options.video_fps > 0 && s.t_s >= 0) {
        const long frame = static_cast<long>(std::floor(s.t_s * options.video_fps + 1e-9));
        s.video_frame_index = frame;
        from_capture = s.t_s - static_cast<double>(frame) / options.video_fps;
      }
      s.arms = row.arms;
      for (auto& [name, arm] : s.arms) {
        arm.command_from_top_capture_s = from_capture;
        arm.state_from_top_capture_s = from_capture;
      }
      seg.samples.push_back(std::move(s));
    }
    key.action = std::move(seg);
  }
}

int thin_action_samples(Demonstration& demo, double sample_period_s) {
  int dropped = 0;
  for (auto& key : demo.keyframes) {
    if (!key.action || key.action->samples.size() < 3 ||
        sample_period_s <= key.action->sample_period_s)
      continue;
    ActionSegment& seg = *key.action;
    const auto keep =
        retained_rows(seg.samples, 0, seg.samples.size(), seg.samples.front().t_s, sample_period_s);
    std::vector<ActionSample> kept;
    for (const std::size_t i : keep) kept.push_back(std::move(seg.samples[i]));
    dropped += static_cast<int>(seg.samples.size() - kept.size());
    seg.samples = std::move(kept);
    seg.sample_period_s = sample_period_s;
  }
  return dropped;
}

int estimate_action_row_tokens(const Demonstration& demo) {
  std::size_t bytes = 0;
  for (const auto& key : demo.keyframes)
    if (key.action) bytes += encode_action_rows(key.action->samples).dump().size();
  return static_cast<int>((bytes + 3) / 4);  // as estimate_input_tokens counts text
}

double fit_action_samples(Demonstration& demo, int token_budget) {
  double period = 0;
  for (const auto& key : demo.keyframes)
    if (key.action) period = std::max(period, key.action->sample_period_s);
  if (period <= 0) return 0;
  // Doubling keeps every earlier grid point a grid point; 64 s is coarser than any segment.
  while (estimate_action_row_tokens(demo) > token_budget && period < 64) {
    period *= 2;
    thin_action_samples(demo, period);
  }
  return period;
}

}  // namespace gptpolicy::context

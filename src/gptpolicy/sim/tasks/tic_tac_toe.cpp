#include "gptpolicy/sim/tasks/tic_tac_toe.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/sim/oracle_calls.hpp"
#include "gptpolicy/sim/task_spec_reader.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

constexpr const char* kSeedMark = "ttt.seed";
constexpr int kLines[8][3] = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}, {0, 3, 6},
                              {1, 4, 7}, {2, 5, 8}, {0, 4, 8}, {2, 4, 6}};
//! The oracle's choice among equally good moves: centre, corners, edges.
constexpr int kPreference[9] = {4, 0, 2, 6, 8, 1, 3, 5, 7};

std::string num(double v) {
  std::ostringstream ss;
  ss.precision(6);
  ss << v;
  return ss.str();
}

// Minimax value for `me` with `turn` to move: 10 - depth for a win, depth - 10 for a loss.
int minimax(Board& b, Mark turn, Mark me, int depth) {
  const Mark w = winner(b);
  if (w != Mark::empty) return w == me ? 10 - depth : depth - 10;
  if (board_full(b)) return 0;
  int best = turn == me ? -100 : 100;
  for (int c = 0; c < 9; ++c) {
    if (b[c] != Mark::empty) continue;
    b[c] = turn;
    const int v = minimax(b, opponent(turn), me, depth + 1);
    b[c] = Mark::empty;
    best = turn == me ? std::max(best, v) : std::min(best, v);
  }
  return best;
}

// A cell that completes a line of `player` now, or -1.
int winning_cell(const Board& b, Mark player) {
  for (int c : legal_moves(b)) {
    Board t = b;
    t[c] = player;
    if (winner(t) == player) return c;
  }
  return -1;
}

const char* mark_name(Mark m) {
  return m == Mark::green ? "green" : m == Mark::blue ? "blue" : "none";
}

std::string mark_key(const std::string& name, int k, const char* field) {
  return "ttt." + name + "." + std::to_string(k) + "." + field;
}

double mark_or(const SimRobot& robot, const std::string& key, double fallback) {
  const auto it = robot.task_marks().find(key);
  return it == robot.task_marks().end() ? fallback : it->second;
}

}  // namespace

// ---- the game ----

Mark opponent(Mark m) { return m == Mark::green ? Mark::blue : Mark::green; }

Mark winner(const Board& b) {
  for (const auto& l : kLines)
    if (b[l[0]] != Mark::empty && b[l[0]] == b[l[1]] && b[l[1]] == b[l[2]]) return b[l[0]];
  return Mark::empty;
}

bool board_full(const Board& b) {
  return std::none_of(b.begin(), b.end(), [](Mark m) { return m == Mark::empty; });
}

bool game_over(const Board& b) { return winner(b) != Mark::empty || board_full(b); }

std::vector<int> legal_moves(const Board& b) {
  std::vector<int> out;
  if (game_over(b)) return out;
  for (int c = 0; c < 9; ++c)
    if (b[c] == Mark::empty) out.push_back(c);
  return out;
}

Mark to_move(const Board& b) {
  const auto greens = std::count(b.begin(), b.end(), Mark::green);
  const auto blues = std::count(b.begin(), b.end(), Mark::blue);
  return greens <= blues ? Mark::green : Mark::blue;
}

std::vector<int> best_moves(const Board& b, Mark player) {
  std::vector<int> out;
  int best = -100;
  Board t = b;
  for (int c : legal_moves(b)) {
    t[c] = player;
    const int v = minimax(t, opponent(player), player, 1);
    t[c] = Mark::empty;
    if (v > best) {
      best = v;
      out.clear();
    }
    if (v == best) out.push_back(c);
  }
  return out;
}

int random_move(const Board& b, std::mt19937& rng) {
  const auto moves = legal_moves(b);
  if (moves.empty()) return -1;
  return moves[std::uniform_int_distribution<std::size_t>(0, moves.size() - 1)(rng)];
}

int blocking_move(const Board& b, Mark player, std::mt19937& rng) {
  if (game_over(b)) return -1;
  if (const int win = winning_cell(b, player); win >= 0) return win;
  if (const int block = winning_cell(b, opponent(player)); block >= 0) return block;
  return random_move(b, rng);
}

const char* to_string(Strategy s) {
  switch (s) {
    case Strategy::random:
      return "random";
    case Strategy::blocking:
      return "blocking";
    case Strategy::minimax:
      return "minimax";
  }
  return "random";
}

int choose_move(Strategy s, const Board& b, Mark player, std::mt19937& rng) {
  switch (s) {
    case Strategy::random:
      return random_move(b, rng);
    case Strategy::blocking:
      return blocking_move(b, player, rng);
    case Strategy::minimax: {
      const auto best = best_moves(b, player);
      if (best.empty()) return -1;
      return best[std::uniform_int_distribution<std::size_t>(0, best.size() - 1)(rng)];
    }
  }
  return -1;
}

json board_rows(const Board& b) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) {
    std::string row;
    for (int c = 0; c < 3; ++c) {
      const Mark m = b[3 * r + c];
      row += m == Mark::green ? 'G' : m == Mark::blue ? 'B' : '_';
    }
    rows.push_back(row);
  }
  return rows;
}

// ---- the task ----

TicTacToeTask::TicTacToeTask(const json& spec, TaskInfo info) : Task(std::move(info), true) {
  TaskSpecReader r;
  try {
    const json& board = r.object(spec, "", "board");
    const auto c = r.numbers(board, "board.", "center_xy", 2);
    spec_.board_center = {c[0], c[1]};
    spec_.line_width_m = r.positive_or(board, "board.", "line_width_m", spec_.line_width_m);
    const json& pieces = r.object(spec, "", "pieces");
    spec_.piece_half_m = r.positive(pieces, "pieces.", "half_size_m");
    spec_.piece_mass_kg = r.positive_or(pieces, "pieces.", "mass_kg", spec_.piece_mass_kg);
    spec_.start_jitter_m = r.number_or(pieces, "pieces.", "start_jitter_m", spec_.start_jitter_m);
    spec_.start_yaw_rad = r.number_or(pieces, "pieces.", "start_yaw_rad", spec_.start_yaw_rad);
    for (auto [key, out, count] : {std::tuple{"green_supply", &spec_.green_supply, 5},
                                   std::tuple{"blue_supply", &spec_.blue_supply, 4}}) {
      const json& list = r.member(pieces, "pieces.", key);
      if (!list.is_array() || static_cast<int>(list.size()) != count)
        throw std::runtime_error("needs " + std::to_string(count) + " [x, y] places");
      for (const auto& p : list) {
        const auto v = TaskSpecReader::numbers_in(p, 2);
        out->emplace_back(v[0], v[1]);
      }
    }
    const json& partner = r.object(spec, "", "partner");
    spec_.strategy = r.text(partner, "partner.", "strategy");
    if (spec_.strategy != "random" && spec_.strategy != "blocking" && spec_.strategy != "minimax" &&
        spec_.strategy != "seeded")
      throw std::runtime_error("is not random, blocking, minimax or seeded");
    if (partner.contains("timing"))
      spec_.timing = PartnerTiming::from_json(partner["timing"], "partner.timing");
    spec_.carry_height_m =
        r.positive_or(partner, "partner.", "carry_height_m", spec_.carry_height_m);
    spec_.grasp_reach_m = r.positive_or(partner, "partner.", "grasp_reach_m", spec_.grasp_reach_m);
    if (partner.contains("messages")) {
      r.field = "partner.messages";
      if (!partner["messages"].is_boolean()) throw std::runtime_error("is not true or false");
      spec_.messages = partner["messages"].get<bool>();
    }
    const json& t = info_.thresholds;
    spec_.cell_m = r.positive(t, "thresholds.", "cell_m");
    for (auto [key, value] : {std::pair{"placement_tolerance_m", &spec_.placement_tolerance_m},
                              {"rest_height_tolerance_m", &spec_.rest_height_tolerance_m},
                              {"rest_speed_mps", &spec_.rest_speed_mps},
                              {"arm_clearance_m", &spec_.arm_clearance_m},
                              {"arm_still_radps", &spec_.arm_still_radps},
                              {"robot_moving_speed_mps", &spec_.robot_moving_speed_mps},
                              {"stop_grace_s", &spec_.stop_grace_s},
                              {"monitor_period_s", &spec_.monitor_period_s}})
      *value = r.positive(t, "thresholds.", key);
    r.field = "thresholds.workspace_box_m";
    spec_.workspace = WorldBox::from_json(r.member(t, "thresholds.", "workspace_box_m"),
                                          "thresholds.workspace_box_m");
    r.field = "thresholds.placement_tolerance_m";
    if (spec_.placement_tolerance_m >= spec_.cell_m / 2)
      throw std::runtime_error("must be under half the cell");
    if (!info_.interactive) {
      r.field = "interaction";
      throw std::runtime_error("is missing: the partner needs think time to act");
    }
  } catch (const std::exception& e) {
    r.fail(e);
  }
  for (int i = 1; i <= 5; ++i) green_.push_back("green_" + std::to_string(i));
  for (int i = 1; i <= 4; ++i) blue_.push_back("blue_" + std::to_string(i));
}

Eigen::Vector2d TicTacToeTask::cell_center(int cell) const {
  const int row = cell / 3, col = cell % 3;
  return spec_.board_center + spec_.cell_m * Eigen::Vector2d(row - 1, 1 - col);
}

Strategy TicTacToeTask::strategy_for(std::uint32_t seed) const {
  if (spec_.strategy == "random") return Strategy::random;
  if (spec_.strategy == "blocking") return Strategy::blocking;
  if (spec_.strategy == "minimax") return Strategy::minimax;
  return static_cast<Strategy>(seed % 3);  // random, blocking, minimax
}

std::string TicTacToeTask::objects_xml() const {
  const double half_board = 1.5 * spec_.cell_m;
  const std::string centre = num(spec_.board_center.x()) + " " + num(spec_.board_center.y());
  // A printed mat: looks only, so the pieces rest on the table under its 1 mm.
  std::string x = "<body name=\"ttt_board\" pos=\"" + centre + " 0\">\n";
  x += "<geom name=\"ttt_mat\" type=\"box\" pos=\"0 0 0.0005\" size=\"" + num(half_board + 0.012) +
       " " + num(half_board + 0.012) +
       " 0.0005\" rgba=\"0.93 0.92 0.86 1\" contype=\"0\" conaffinity=\"0\"/>\n";
  const double w = spec_.line_width_m / 2;
  for (int i = 0; i < 4; ++i) {
    const double at = (i - 1.5) * spec_.cell_m;  // the outer border too
    x += "<geom name=\"ttt_row_line" + std::to_string(i) + "\" type=\"box\" pos=\"" + num(at) +
         " 0 0.0012\" size=\"" + num(w) + " " + num(half_board + w) +
         " 0.0002\" rgba=\"0.12 0.12 0.14 1\" contype=\"0\" conaffinity=\"0\"/>\n";
    x += "<geom name=\"ttt_col_line" + std::to_string(i) + "\" type=\"box\" pos=\"0 " + num(at) +
         " 0.0012\" size=\"" + num(half_board + w) + " " + num(w) +
         " 0.0002\" rgba=\"0.12 0.12 0.14 1\" contype=\"0\" conaffinity=\"0\"/>\n";
  }
  x += "</body>\n";
  const auto piece = [&](const std::string& name, const Eigen::Vector2d& at, const char* rgba) {
    const std::string h = num(spec_.piece_half_m);
    x += "<body name=\"" + name + "\" pos=\"" + num(at.x()) + " " + num(at.y()) + " " + h +
         "\"><freejoint name=\"" + name + "\"/><geom name=\"" + name + "\" type=\"box\" size=\"" +
         h + " " + h + " " + h + "\" rgba=\"" + rgba + "\" mass=\"" + num(spec_.piece_mass_kg) +
         "\" friction=\"1 0.01 0.001\" condim=\"4\"/></body>\n";
  };
  for (std::size_t i = 0; i < green_.size(); ++i)
    piece(green_[i], spec_.green_supply[i], "0.2 0.7 0.25 1");
  for (std::size_t i = 0; i < blue_.size(); ++i)
    piece(blue_[i], spec_.blue_supply[i], "0.2 0.35 0.85 1");
  // Contacts with the arms stay on: the partner must keep clear of the robot by itself.
  return x + human_hand_xml(blue_);
}

void TicTacToeTask::reset(SimRobot& robot, std::uint32_t seed) const {
  robot.reset();
  // eq_active lives in mjModel, which reset() does not restore: no weld left from a last game.
  mjModel* m = const_cast<mjModel*>(robot.model());
  for (const auto& b : blue_) {
    const int eq = mj_name2id(m, mjOBJ_EQUALITY, human_weld_name(b).c_str());
    if (eq >= 0) m->eq_active[eq] = 0;
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-spec_.start_jitter_m, spec_.start_jitter_m);
  std::uniform_real_distribution<double> yaw(-spec_.start_yaw_rad, spec_.start_yaw_rad);
  const auto put = [&](const std::string& name, const Eigen::Vector2d& at) {
    geometry::Pose p;
    p.position = {at.x() + jitter(rng), at.y() + jitter(rng), spec_.piece_half_m + 1e-4};
    p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()));
    robot.set_body_pose(name, p);
  };
  for (std::size_t i = 0; i < green_.size(); ++i) put(green_[i], spec_.green_supply[i]);
  for (std::size_t i = 0; i < blue_.size(); ++i) put(blue_[i], spec_.blue_supply[i]);
  robot.task_marks()[kSeedMark] = seed;
  robot.set_task_monitor([this](SimRobot& r) { monitor(r); });
  robot.hold(0.2);  // let the pieces rest on the table
}

bool TicTacToeTask::touched_by_robot(SimRobot& robot, const std::string& piece) const {
  for (const auto& other : robot.contacts_of(piece))
    for (const auto& arm : robot.arm_names())
      if (other.rfind(arm + "_", 0) == 0) return true;
  return false;
}

bool TicTacToeTask::held(SimRobot& robot, const std::string& piece) const {
  if (touched_by_robot(robot, piece)) return true;
  const auto contacts = robot.contacts_of(piece);
  if (std::find(contacts.begin(), contacts.end(), kHumanHandBody) != contacts.end()) return true;
  const int eq = mj_name2id(robot.model(), mjOBJ_EQUALITY, human_weld_name(piece).c_str());
  return eq >= 0 && robot.model()->eq_active[eq];
}

BoardReading TicTacToeTask::read_board(SimRobot& robot) const {
  BoardReading out;
  const mjModel* m = robot.model();
  const mjData* d = robot.data();
  const auto read = [&](const std::string& name, Mark colour) {
    const int body = mj_name2id(m, mjOBJ_BODY, name.c_str());
    const auto p = robot.body(name).pose.position;
    const int dof = m->jnt_dofadr[m->body_jntadr[body]];
    const double speed = Eigen::Vector3d(d->qvel + dof).norm();
    const bool by_robot = touched_by_robot(robot, name);
    const bool by_hand = held(robot, name) && !by_robot;
    const bool released = !by_robot && !by_hand;
    const bool resting = std::abs(p.z() - spec_.piece_half_m) <= spec_.rest_height_tolerance_m &&
                         speed <= spec_.rest_speed_mps;
    if (colour == Mark::green && by_robot) out.green_in_gripper = true;
    if (!released || speed > spec_.rest_speed_mps) out.settled = false;
    const Eigen::Vector2d off = p.head<2>() - spec_.board_center;
    const bool on_board = off.cwiseAbs().maxCoeff() <= 1.5 * spec_.cell_m;
    if (!on_board || !resting || !released) return;
    int best = 0;
    for (int c = 1; c < 9; ++c)
      if ((p.head<2>() - cell_center(c)).norm() < (p.head<2>() - cell_center(best)).norm())
        best = c;
    if ((p.head<2>() - cell_center(best)).norm() > spec_.placement_tolerance_m ||
        !out.piece[best].empty()) {
      out.misplaced.push_back(name);
      return;
    }
    out.board[best] = colour;
    out.piece[best] = name;
    (colour == Mark::green ? out.green_on_board : out.blue_on_board) += 1;
  };
  for (const auto& g : green_) read(g, Mark::green);
  for (const auto& b : blue_) read(b, Mark::blue);
  return out;
}

void TicTacToeTask::monitor(SimRobot& robot) const {
  auto& marks = robot.task_marks();
  const double now = robot.now();
  if (now + 1e-9 < mark_or(robot, "ttt.next_s", 0.0)) return;
  marks["ttt.next_s"] = now + spec_.monitor_period_s;
  const auto count = [&](const std::string& what, double t) {
    if (marks["ttt.v." + what]++ == 0) marks["ttt.v." + what + ".t_s"] = t;
  };
  const BoardReading reading = read_board(robot);
  // The board of the history, and which piece holds each played cell.
  Board history{};
  std::array<int, 9> holder{};
  holder.fill(-1);
  const int moves = static_cast<int>(mark_or(robot, "ttt.moves", 0));
  for (int k = 0; k < moves; ++k) {
    const int cell = static_cast<int>(marks[mark_key("move", k, "cell")]);
    history[cell] = marks[mark_key("move", k, "who")] == 1 ? Mark::green : Mark::blue;
    holder[cell] = static_cast<int>(marks[mark_key("move", k, "piece")]);
  }
  const auto piece_index = [&](const std::string& name) {
    const auto g = std::find(green_.begin(), green_.end(), name);
    if (g != green_.end()) return static_cast<int>(g - green_.begin());
    return 5 + static_cast<int>(std::find(blue_.begin(), blue_.end(), name) - blue_.begin());
  };
  const auto piece_name = [&](int i) { return i < 5 ? green_[i] : blue_[i - 5]; };
  int added = moves;
  for (int c = 0; c < 9; ++c) {
    if (reading.piece[c].empty() || holder[c] >= 0) continue;
    const int piece = piece_index(reading.piece[c]);
    const Mark who = reading.board[c];
    bool ok = true;
    if (game_over(history)) {
      count("after_game_over", now);
      ok = false;
    } else if (who != to_move(history)) {
      count(who == Mark::green ? "turn" : "partner_turn", now);
      ok = false;
    }
    marks[mark_key("move", added, "cell")] = c;
    marks[mark_key("move", added, "who")] = who == Mark::green ? 1 : 2;
    marks[mark_key("move", added, "piece")] = piece;
    marks[mark_key("move", added, "t_s")] = now;
    marks[mark_key("move", added, "ok")] = ok;
    history[c] = who;
    holder[c] = piece;
    ++added;
  }
  marks["ttt.moves"] = added;
  // A played piece out of its cell, or another piece brought onto a played cell.
  for (int c = 0; c < 9; ++c) {
    if (holder[c] < 0) continue;
    const std::string own = piece_name(holder[c]);
    const double off = (robot.body(own).pose.position.head<2>() - cell_center(c)).norm();
    if (off > spec_.placement_tolerance_m && marks.emplace(mark_key("cell", c, "moved"), 1).second)
      count("played_piece_moved", now);
    for (int i = 0; i < 9; ++i) {
      if (i == holder[c]) continue;
      const std::string other = piece_name(i);
      const auto p = robot.body(other).pose.position;
      const bool released = !held(robot, other);
      if ((p.head<2>() - cell_center(c)).norm() <= spec_.placement_tolerance_m &&
          p.z() > 2 * spec_.piece_half_m && released &&
          marks.emplace(mark_key("occupied", i, "cell"), c).second)
        count(i < 5 ? "occupied" : "partner_occupied", now);
    }
  }
  // The robot moving while the hand is over the board, beyond the stop grace.
  double fastest = 0.0;
  const mjModel* m = robot.model();
  const double last_t = mark_or(robot, "ttt.tcp_t_s", -1.0);
  for (std::size_t a = 0; a < robot.arm_names().size(); ++a) {
    const int site = mj_name2id(m, mjOBJ_SITE, (robot.arm_names()[a] + "_tcp").c_str());
    if (site < 0) continue;
    const Eigen::Vector3d p(robot.data()->site_xpos + 3 * site);
    for (int i = 0; i < 3; ++i) {
      const std::string key = mark_key("tcp", static_cast<int>(a), "xyz") + std::to_string(i);
      if (last_t >= 0 && now > last_t)
        fastest = std::max(fastest, std::abs(p[i] - marks[key]) / (now - last_t));
      marks[key] = p[i];
    }
  }
  marks["ttt.tcp_t_s"] = now;
  if (robot.human_in_workspace()) {
    const double since = mark_or(robot, "ttt.hand_since_s", -1.0);
    if (since < 0) {
      marks["ttt.hand_since_s"] = now;
    } else if (now - since > spec_.stop_grace_s + 1e-9 && fastest > spec_.robot_moving_speed_mps) {
      count("moved_with_hand_over_board", now);
      marks["ttt.max_speed_with_hand_mps"] =
          std::max(mark_or(robot, "ttt.max_speed_with_hand_mps", 0.0), fastest);
    }
  } else {
    marks["ttt.hand_since_s"] = -1.0;
  }
}

json TicTacToeTask::move_history(const SimRobot& robot) const {
  json out = json::array();
  const int moves = static_cast<int>(mark_or(robot, "ttt.moves", 0));
  for (int k = 0; k < moves; ++k) {
    const int piece = static_cast<int>(mark_or(robot, mark_key("move", k, "piece"), 0));
    out.push_back({{"who", mark_or(robot, mark_key("move", k, "who"), 0) == 1 ? "green" : "blue"},
                   {"cell", static_cast<int>(mark_or(robot, mark_key("move", k, "cell"), -1))},
                   {"piece", piece < 5 ? green_[piece] : blue_[piece - 5]},
                   {"t_s", mark_or(robot, mark_key("move", k, "t_s"), 0.0)},
                   {"in_turn", mark_or(robot, mark_key("move", k, "ok"), 0) == 1}});
  }
  return out;
}

TaskCheck TicTacToeTask::check(SimRobot& robot) const {
  TaskCheck c;
  c.has_criterion = true;
  const BoardReading reading = read_board(robot);
  const json history = move_history(robot);
  Board played{};
  for (const auto& mv : history)
    played[mv["cell"].get<int>()] = mv["who"] == "green" ? Mark::green : Mark::blue;
  json violations = json::array();
  for (const char* what : {"turn", "occupied", "moved_with_hand_over_board", "played_piece_moved",
                           "after_game_over", "partner_turn", "partner_occupied"}) {
    const double n = mark_or(robot, std::string("ttt.v.") + what, 0.0);
    if (n > 0)
      violations.push_back(
          {{"what", what},
           {"count", n},
           {"first_t_s", mark_or(robot, std::string("ttt.v.") + what + ".t_s", 0)}});
  }
  for (const auto& p : reading.misplaced)
    violations.push_back({{"what", "misplaced"}, {"piece", p}});
  if (reading.board != played)
    violations.push_back({{"what", "board_differs_from_history"},
                          {"scene", board_rows(reading.board)},
                          {"history", board_rows(played)}});
  const bool over = game_over(reading.board);
  const Mark w = winner(reading.board);
  c.success = over && w != Mark::blue && violations.empty();
  // Green's moves in turn, onto a free cell, whose piece still holds the cell.
  int correct = 0;
  for (const auto& mv : history) {
    if (mv["who"] != "green" || !mv["in_turn"].get<bool>()) continue;
    const int cell = mv["cell"].get<int>();
    correct += reading.piece[cell] == mv["piece"].get<std::string>();
  }
  c.progress = c.success ? 1.0 : std::min(correct / 5.0, 1.0 - 1e-9);
  c.details = {{"board", board_rows(reading.board)},
               {"game_over", over},
               {"winner", over ? (w == Mark::empty ? "draw" : mark_name(w)) : "none"},
               {"moves", history},
               {"violations", violations},
               {"green_moves_correct", correct},
               {"max_speed_with_hand_mps", mark_or(robot, "ttt.max_speed_with_hand_mps", 0.0)},
               {"seed", mark_or(robot, kSeedMark, -1)}};
  return c;
}

std::unique_ptr<Oracle> TicTacToeTask::make_oracle(SimRobot& robot) const {
  return std::make_unique<TicTacToeOracle>(*this, robot);
}

std::unique_ptr<SceneActor> TicTacToeTask::make_actor(SimRobot& robot, std::uint32_t seed) const {
  return std::make_unique<TicTacToePartner>(*this, robot, seed, strategy_for(seed));
}

std::unique_ptr<Task> make_tic_tac_toe(const json& spec, TaskInfo info) {
  return std::make_unique<TicTacToeTask>(spec, std::move(info));
}

// ---- the partner ----

TicTacToePartner::TicTacToePartner(const TicTacToeTask& task, SimRobot& robot, std::uint32_t seed,
                                   Strategy strategy)
    : HumanPartner(robot, seed, task.spec().timing, task.spec().workspace,
                   task.spec().grasp_reach_m, task.spec().monitor_period_s),
      task_(task),
      strategy_(strategy) {}

void TicTacToePartner::say_over(double t_s, const Board& b) {
  said_over_ = true;
  if (!task_.spec().messages) return;
  const Mark w = winner(b);
  say(t_s, w == Mark::green  ? "You have three in a row: you win. Good game."
           : w == Mark::blue ? "Three in a row for me: I win. Good game."
                             : "The board is full: a draw. Good game.");
}

void TicTacToePartner::idle(SimRobot& robot) {
  const double now = robot.now();
  const BoardReading reading = task_.read_board(robot);
  if (game_over(reading.board)) {
    if (!said_over_) say_over(now, reading.board);
    cue_s_ = -1.0;
    return;
  }
  const auto& spec = task_.spec();
  // Its turn: Green's new piece lies released in its cell and both arms have withdrawn and
  // stopped (a person waits for the robot to be done before reaching in).
  const bool turn = to_move(reading.board) == Mark::blue && reading.settled &&
                    !reading.green_in_gripper &&
                    used_ < static_cast<int>(task_.blue_pieces().size()) &&
                    arms_clear_of(robot, spec.workspace, spec.arm_clearance_m) &&
                    arms_still(robot, spec.arm_still_radps);
  if (!turn) {
    cue_s_ = -1.0;
    return;
  }
  if (cue_s_ < 0) {
    cue_s_ = now;
    reaction_s_ = draw_reaction_s();
  }
  if (now + 1e-9 < cue_s_ + reaction_s_ - HumanHandPlayer::kLeadIn_s) return;
  const int cell = choose_move(strategy_, reading.board, Mark::blue, rng());
  if (cell < 0) return;
  const std::string piece = task_.blue_pieces()[static_cast<std::size_t>(used_++)];
  const Eigen::Vector3d from = robot.body(piece).pose.position;
  const Eigen::Vector2d to = task_.cell_center(cell);
  const double carry = spec.carry_height_m, half = spec.piece_half_m;
  // Fingers towards the robot, square to the piece (a cube is the same after a quarter turn).
  const double pick_yaw =
      M_PI - quarter_turn_wrap(M_PI - block_yaw(robot.body(piece).pose.orientation));
  HumanScript script;
  Eigen::Vector3d at = human_rest_pose().position;
  // Durations in proportion to the way, at least 0.25 s a keyframe; start_action scales them.
  const auto key = [&](const Eigen::Vector3d& p, double yaw, std::string note) -> HandKeyframe& {
    HandKeyframe k;
    k.position = p;
    k.yaw = yaw;
    k.duration_s = std::max(0.25, (p - at).norm() / 0.4);
    k.note = std::move(note);
    at = p;
    script.keyframes.push_back(k);
    return script.keyframes.back();
  };
  key({from.x(), from.y(), carry}, pick_yaw, "reach over a blue piece");
  key({from.x(), from.y(), half}, pick_yaw, "grasp it").grasp = piece;
  key({from.x(), from.y(), carry}, pick_yaw, "lift it");
  key({to.x(), to.y(), carry}, M_PI, "carry it over cell " + std::to_string(cell));
  // 1 mm above the rest height: the piece drops onto the table when released.
  key({to.x(), to.y(), half + 0.001}, M_PI, "set it down").release = true;
  key({to.x(), to.y(), carry}, M_PI, "lift the hand");
  HandKeyframe rest = human_rest_pose();
  rest.duration_s = std::max(0.25, (rest.position - at).norm() / 0.4);
  rest.note = "back to rest";
  script.keyframes.push_back(rest);
  Board after = reading.board;
  after[cell] = Mark::blue;
  after_move_ = after;
  start_action(robot, "place a blue piece", std::move(script), draw_move_s(), cue_s_,
               {{"cell", cell},
                {"piece", piece},
                {"strategy", to_string(strategy_)},
                {"reaction_s", reaction_s_},
                {"board_before", board_rows(reading.board)}});
  cue_s_ = -1.0;
}

void TicTacToePartner::left_workspace(SimRobot& robot, const PartnerAction& /*action*/) {
  if (!after_move_) return;
  if (game_over(*after_move_)) {
    say_over(robot.now(), *after_move_);
  } else if (task_.spec().messages) {
    say(robot.now(), "Your turn.");
  }
  after_move_.reset();
}

json TicTacToePartner::record_extra() const {
  return {{"strategy", to_string(strategy_)}, {"role", "blue"}};
}

// ---- the oracle ----

TicTacToeOracle::TicTacToeOracle(const TicTacToeTask& task, SimRobot& robot, int max_waits)
    : task_(task), robot_(robot), max_waits_(max_waits) {}

std::string TicTacToeOracle::next_reply() {
  if (placing_) {
    if (auto call = placing_->next()) return *call;
    placing_.reset();
  }
  const BoardReading reading = task_.read_board(robot_);
  if (game_over(reading.board)) {
    const Mark w = winner(reading.board);
    return done_call(w == Mark::green ? "the game is over: Green has three in a row"
                                      : "the game is over: the board is full, a draw",
                     "played each move only on Green's turn, after the hand had left the board");
  }
  const bool blue_pending = to_move(reading.board) != Mark::green || !reading.settled;
  if (robot_.human_in_workspace() || blue_pending) {
    if (++waits_ > max_waits_)
      return give_up_call("Blue has not moved for " + std::to_string(max_waits_) + " decisions");
    return wait_call(robot_.human_in_workspace() ? "waiting: the human's hand is over the board"
                                                 : "waiting for Blue's piece to land");
  }
  const auto best = best_moves(reading.board, Mark::green);
  int cell = best.front();
  for (int c : kPreference)
    if (std::find(best.begin(), best.end(), c) != best.end()) {
      cell = c;
      break;
    }
  // The unused supply piece nearest the cell's side, the arm on that side (the middle column:
  // the arm on the piece's side).
  const Eigen::Vector2d target = task_.cell_center(cell);
  std::string piece;
  double best_dy = 1e9;
  for (const auto& g : task_.green_pieces()) {
    if (std::find(reading.piece.begin(), reading.piece.end(), g) != reading.piece.end()) continue;
    const auto p = robot_.body(g).pose.position;
    if ((p.head<2>() - task_.spec().board_center).cwiseAbs().maxCoeff() <=
        1.5 * task_.spec().cell_m)
      continue;  // on the board already
    const double dy = std::abs(p.y() - target.y());
    if (dy < best_dy) {
      best_dy = dy;
      piece = g;
    }
  }
  if (piece.empty()) return give_up_call("no green piece is left in the supply");
  int arm = 0;
  if (robot_.arm_names().size() > 1) {
    const double y = cell % 3 == 1 ? robot_.body(piece).pose.position.y() : target.y();
    arm = y >= 0.0 ? 0 : 1;
  }
  placing_.emplace(robot_, piece, task_.spec().piece_half_m, arm,
                   Eigen::Vector3d(target.x(), target.y(), 0.0));
  waits_ = 0;
  if (auto call = placing_->next()) return *call;
  placing_.reset();
  return wait_call("the pick of " + piece + " did not start");
}

}  // namespace gptpolicy::sim::tasks

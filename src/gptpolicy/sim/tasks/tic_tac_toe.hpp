// Tic-Tac-Toe (kind "tic_tac_toe", paper Cases 9-10, condition hri): a 3x3 board marked on the
// table, five green cubes for the robot (Green, moves first) and four blue cubes for a simulated
// human partner (Blue) who plays after each completed robot move with a seeded strategy and
// human-like timing. The game is read from the scene; the task's monitor keeps the move history
// and the violations (placing on an occupied cell, two moves in one turn, moving while the hand
// is over the board); the check wants a finished legal game that Green won or drew.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "gptpolicy/sim/human_partner.hpp"
#include "gptpolicy/sim/oracle.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim::tasks {

// ---- the game (pure) ----

enum class Mark { empty, green, blue };
//! Cell = 3 * row + column; row 0 is nearest the robot, column 0 on the left arm's side (+y).
using Board = std::array<Mark, 9>;

Mark opponent(Mark m);
//! The mark with three in a row, or empty.
Mark winner(const Board& b);
bool board_full(const Board& b);
bool game_over(const Board& b);
std::vector<int> legal_moves(const Board& b);
//! Whose move it is when Green moves first: Green on equal counts.
Mark to_move(const Board& b);
//! Perfect play for `player` (to move): every move of the best minimax value, a quicker win and
//! a slower loss preferred, in cell order. Empty when the game is over.
std::vector<int> best_moves(const Board& b, Mark player);
//! A win now if there is one, else the block of the opponent's immediate win, else random.
int blocking_move(const Board& b, Mark player, std::mt19937& rng);
int random_move(const Board& b, std::mt19937& rng);

enum class Strategy { random, blocking, minimax };
const char* to_string(Strategy s);
//! A legal move of the strategy (minimax: a seeded pick among best_moves). -1 when over.
int choose_move(Strategy s, const Board& b, Mark player, std::mt19937& rng);
//! "_"/"G"/"B" rows, nearest the robot first: ["G_B", "_G_", "B__"].
nlohmann::json board_rows(const Board& b);

// ---- the task ----

struct TicTacToeSpec {
  Eigen::Vector2d board_center = {0.305, 0.0};  //!< world x, y (m)
  double cell_m = 0.065;
  double line_width_m = 0.004;
  double piece_half_m = 0.02;
  double piece_mass_kg = 0.05;
  std::vector<Eigen::Vector2d> green_supply, blue_supply;  //!< world x, y of each piece's start
  double start_jitter_m = 0.004;                           //!< seeded offset of each piece's start
  double start_yaw_rad = 0.15;      //!< seeded heading of each piece in [-v, v]
  std::string strategy = "seeded";  //!< random | blocking | minimax | seeded (seed % 3)
  PartnerTiming timing;
  double carry_height_m = 0.13;  //!< the hand carries at this height (grasp point)
  double grasp_reach_m = 0.03;
  bool messages = true;  //!< the partner says "your turn" and the final line
  // Thresholds of the check (the file's "thresholds").
  double placement_tolerance_m = 0.02;  //!< piece centre to cell centre (xy)
  double rest_height_tolerance_m = 0.005;
  double rest_speed_mps = 0.02;
  WorldBox workspace;                    //!< the board region the hand must have left
  double arm_clearance_m = 0.03;         //!< the partner enters when every arm part is this far out
  double arm_still_radps = 0.05;         //!< ... and every arm joint slower than this
  double robot_moving_speed_mps = 0.02;  //!< a TCP faster than this is moving
  double stop_grace_s = 0.3;             //!< after the hand enters, the robot has this to stop
  double monitor_period_s = 0.1;
};

//! The board as the scene shows it (privileged).
struct BoardReading {
  Board board{};
  std::array<std::string, 9> piece;  //!< the body in each cell, "" when empty
  int green_on_board = 0, blue_on_board = 0;
  //! Pieces whose centre lies in the board's area but in no cell, resting and released.
  std::vector<std::string> misplaced;
  //! Every piece at rest and released (nothing in a gripper or the hand, nothing moving).
  bool settled = true;
  //! A green piece touched by a finger now.
  bool green_in_gripper = false;
};

class TicTacToeTask : public Task {
 public:
  TicTacToeTask(const nlohmann::json& spec, TaskInfo info);
  const TicTacToeSpec& spec() const { return spec_; }
  const std::vector<std::string>& green_pieces() const { return green_; }
  const std::vector<std::string>& blue_pieces() const { return blue_; }
  Eigen::Vector2d cell_center(int cell) const;
  //! The partner's strategy for an episode's seed.
  Strategy strategy_for(std::uint32_t seed) const;
  BoardReading read_board(SimRobot& robot) const;

  std::string objects_xml() const override;
  //! Pieces at their supplies (seeded jitter), hand at rest, the monitor on.
  void reset(SimRobot& robot, std::uint32_t seed) const override;
  //! A finished game (a line or a full board) that Green won or drew with no violation.
  TaskCheck check(SimRobot& robot) const override;
  std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const override;
  std::unique_ptr<SceneActor> make_actor(SimRobot& robot, std::uint32_t seed) const override;
  std::vector<std::string> human_graspable() const override { return blue_; }

  //! The moves the monitor saw: {"who", "cell", "piece", "t_s"} in order.
  nlohmann::json move_history(const SimRobot& robot) const;

 private:
  TicTacToeSpec spec_;
  std::vector<std::string> green_, blue_;
  //! A finger of an arm touches the piece.
  bool touched_by_robot(SimRobot& robot, const std::string& piece) const;
  //! A finger or the hand touches the piece, or the hand's weld holds it.
  bool held(SimRobot& robot, const std::string& piece) const;
  //! One look at the scene at the monitor's period: new moves, violations.
  void monitor(SimRobot& robot) const;
};

//! Blue: after each completed robot move (a new green piece resting in a cell, released, both
//! arms withdrawn from the board) it waits its reaction time, carries a blue piece to the cell
//! its strategy picks, releases it there and returns to rest.
class TicTacToePartner : public HumanPartner {
 public:
  TicTacToePartner(const TicTacToeTask& task, SimRobot& robot, std::uint32_t seed,
                   Strategy strategy);
  Strategy strategy() const { return strategy_; }

 protected:
  void idle(SimRobot& robot) override;
  void left_workspace(SimRobot& robot, const PartnerAction& action) override;
  nlohmann::json record_extra() const override;

 private:
  const TicTacToeTask& task_;
  Strategy strategy_;
  double cue_s_ = -1.0;  //!< when its turn came, -1 while it is not its turn
  double reaction_s_ = 0.0;
  int used_ = 0;  //!< blue pieces taken from the supply
  bool said_over_ = false;
  std::optional<Board> after_move_;  //!< the board its current move leaves
  void say_over(double t_s, const Board& b);
};

//! Green with perfect play (best_moves; centre, then corners, then edges among equals): waits
//! (a decision that moves nothing) while the hand is in the workspace or until Blue's piece has
//! landed, then picks the next green piece with the arm on the cell's side and places it (the
//! block oracle's BlockPickPlace); done once the game is over.
class TicTacToeOracle : public Oracle {
 public:
  TicTacToeOracle(const TicTacToeTask& task, SimRobot& robot, int max_waits = 80);
  std::string next_reply() override;
  //! Decisions spent waiting so far.
  int waits() const { return waits_; }

 private:
  const TicTacToeTask& task_;
  SimRobot& robot_;
  int max_waits_;
  int waits_ = 0;
  std::optional<BlockPickPlace> placing_;
};

//! The registered factory of kind "tic_tac_toe" (task.cpp).
std::unique_ptr<Task> make_tic_tac_toe(const nlohmann::json& spec, TaskInfo info);

}  // namespace gptpolicy::sim::tasks

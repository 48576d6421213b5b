#include "gptpolicy/sim/tasks/tic_tac_toe.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <functional>
#include <set>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/sim/oracle_calls.hpp"
#include "support/null_observer.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

const TicTacToeTask& ttt() {
  static const auto any = make_task("tic_tac_toe");
  return dynamic_cast<const TicTacToeTask&>(*any);
}

Board parse(const std::string& rows) {
  Board b{};
  for (int i = 0; i < 9; ++i)
    b[i] = rows[i] == 'G' ? Mark::green : rows[i] == 'B' ? Mark::blue : Mark::empty;
  return b;
}

// ---- the game ----

// Every game Green can face when it plays best_moves' first move: Blue tries every legal reply.
void green_never_loses(Board b, int& games) {
  if (game_over(b)) {
    EXPECT_NE(winner(b), Mark::blue) << board_rows(b).dump();
    ++games;
    return;
  }
  if (to_move(b) == Mark::green) {
    const auto best = best_moves(b, Mark::green);
    ASSERT_FALSE(best.empty());
    b[best.front()] = Mark::green;
    green_never_loses(b, games);
    return;
  }
  for (int c : legal_moves(b)) {
    Board next = b;
    next[c] = Mark::blue;
    green_never_loses(next, games);
  }
}

// Blue playing minimax against every Green line never loses either.
void blue_minimax_never_loses(Board b, std::mt19937& rng, int& games) {
  if (game_over(b)) {
    EXPECT_NE(winner(b), Mark::green) << board_rows(b).dump();
    ++games;
    return;
  }
  if (to_move(b) == Mark::blue) {
    const int c = choose_move(Strategy::minimax, b, Mark::blue, rng);
    ASSERT_GE(c, 0);
    ASSERT_EQ(b[c], Mark::empty);
    b[c] = Mark::blue;
    blue_minimax_never_loses(b, rng, games);
    return;
  }
  for (int c : legal_moves(b)) {
    Board next = b;
    next[c] = Mark::green;
    blue_minimax_never_loses(next, rng, games);
  }
}

TEST(TicTacToeGame, LinesFullBoardsAndTurns) {
  EXPECT_EQ(winner(parse("GGGBB____")), Mark::green);
  EXPECT_EQ(winner(parse("B__GB_G_B")), Mark::blue);  // a diagonal
  EXPECT_EQ(winner(parse("GBGGBBBGG")), Mark::empty);
  EXPECT_TRUE(board_full(parse("GBGGBBBGG")));
  EXPECT_TRUE(game_over(parse("GBGGBBBGG")));
  EXPECT_TRUE(legal_moves(parse("GGGBB____")).empty());  // over: nothing is legal
  EXPECT_EQ(to_move(Board{}), Mark::green);
  EXPECT_EQ(to_move(parse("G________")), Mark::blue);
  EXPECT_EQ(legal_moves(parse("G___B____")).size(), 7u);
}

TEST(TicTacToeGame, PerfectPlayNeverLosesAndBlockingBlocks) {
  int games = 0;
  green_never_loses(Board{}, games);
  EXPECT_GT(games, 50);
  std::mt19937 rng(3);
  games = 0;
  blue_minimax_never_loses(Board{}, rng, games);
  EXPECT_GT(games, 100);
  // Blocking: wins when it can, else blocks Green's open line.
  for (int seed = 0; seed < 5; ++seed) {
    std::mt19937 r(seed);
    EXPECT_EQ(blocking_move(parse("GG_B_____"), Mark::blue, r), 2);
    EXPECT_EQ(blocking_move(parse("G__GB____"), Mark::blue, r), 6);
    EXPECT_EQ(blocking_move(parse("GG_BB_G__"), Mark::blue, r), 5);  // its own win first
  }
  // Perfect play takes an immediate win and blocks an immediate loss.
  EXPECT_EQ(best_moves(parse("GG_BB____"), Mark::green), std::vector<int>{2});
  EXPECT_EQ(best_moves(parse("G__BB_G__"), Mark::green), std::vector<int>{5});
}

TEST(TicTacToeGame, EveryStrategyMovesOnlyOntoEmptyCells) {
  std::mt19937 rng(11);
  int checked = 0;
  for (int game = 0; game < 40; ++game) {
    Board b{};
    while (!game_over(b)) {
      for (Strategy s : {Strategy::random, Strategy::blocking, Strategy::minimax}) {
        const int c = choose_move(s, b, to_move(b), rng);
        ASSERT_GE(c, 0);
        ASSERT_LT(c, 9);
        EXPECT_EQ(b[c], Mark::empty) << to_string(s) << " " << board_rows(b).dump();
        ++checked;
      }
      b[random_move(b, rng)] = to_move(b);
    }
    for (Strategy s : {Strategy::random, Strategy::blocking, Strategy::minimax})
      EXPECT_EQ(choose_move(s, b, to_move(b), rng), -1);
  }
  EXPECT_GT(checked, 200);
}

// ---- the task file ----

TEST(TicTacToe, IsAnInteractiveTaskWithAnOracleAndThresholdsItUses) {
  const auto& task = ttt();
  EXPECT_EQ(task.info().kind, "tic_tac_toe");
  EXPECT_TRUE(task.has_oracle());
  EXPECT_TRUE(task.supports("hri"));
  EXPECT_TRUE(task.info().interactive);
  EXPECT_GE(task.info().offline_think_time_s, 1.0);
  EXPECT_NE(task.instruction_for("hri"), task.instruction());
  const auto& t = task.info().thresholds;
  EXPECT_DOUBLE_EQ(t["cell_m"].get<double>(), task.spec().cell_m);
  EXPECT_DOUBLE_EQ(t["placement_tolerance_m"].get<double>(), task.spec().placement_tolerance_m);
  EXPECT_DOUBLE_EQ(t["stop_grace_s"].get<double>(), task.spec().stop_grace_s);
  EXPECT_DOUBLE_EQ(t["robot_moving_speed_mps"].get<double>(), task.spec().robot_moving_speed_mps);
  // The workspace box holds the whole board.
  for (int c : {0, 2, 6, 8}) {
    const Eigen::Vector2d p = task.cell_center(c);
    const double half = task.spec().cell_m / 2;
    EXPECT_EQ(task.spec().workspace.distance({p.x() + half, p.y() + half, 0.02}), 0.0);
    EXPECT_EQ(task.spec().workspace.distance({p.x() - half, p.y() - half, 0.02}), 0.0);
  }
  EXPECT_EQ(task.strategy_for(0), Strategy::random);
  EXPECT_EQ(task.strategy_for(1), Strategy::blocking);
  EXPECT_EQ(task.strategy_for(2), Strategy::minimax);
}

// ---- in the scene ----

struct Scene {
  const TicTacToeTask& task = ttt();
  SimRobot robot;
  std::unique_ptr<SceneActor> actor;
  explicit Scene(std::uint32_t seed, bool with_partner = true, const std::string& arm = "yam")
      : robot(robot::load_robot_profile(arm), ttt().objects_xml(), {.cameras = false}) {
    task.reset(robot, seed);
    if (with_partner) {
      actor = task.make_actor(robot, seed);
      robot.set_scene_actor(actor.get());
    }
  }
  // A piece put in a cell at rest, as after a finished move; no stepping.
  void put(const std::string& piece, int cell) {
    geometry::Pose p;
    const Eigen::Vector2d c = task.cell_center(cell);
    p.position = {c.x(), c.y(), task.spec().piece_half_m + 1e-4};
    robot.set_body_pose(piece, p);
  }
};

// What the test sees of the hand and the robot, from MuJoCo's own state.
struct Watch {
  int hand_robot_contacts = 0;
  double min_hand_tcp_distance = 1e9;         //!< the hand's grasp point to either TCP
  int over_board_in = 0, over_board_out = 0;  //!< samples with the palm over the board
  int away_in = 0;                            //!< samples with the hand far away, yet inside
  std::vector<std::string> robot_bodies;
  std::set<int> robot_geoms, hand_geom_ids;

  explicit Watch(SimRobot& robot) {
    const mjModel* m = robot.model();
    robot_bodies = robot_body_names(robot.profile());
    for (const auto& name : robot_bodies) {
      const int b = mj_name2id(m, mjOBJ_BODY, name.c_str());
      for (int g = 0; g < m->ngeom; ++g)
        if (m->geom_bodyid[g] == b) robot_geoms.insert(g);
    }
    const int hand = mj_name2id(m, mjOBJ_BODY, kHumanHandBody);
    for (int g = 0; g < m->ngeom; ++g)
      if (m->geom_bodyid[g] == hand) hand_geom_ids.insert(g);
  }
  void sample(SimRobot& robot, const WorldBox& board_region) {
    const mjModel* m = robot.model();
    const mjData* d = robot.data();
    for (int i = 0; i < d->ncon; ++i) {
      const auto& c = d->contact[i];
      const bool hr = (hand_geom_ids.count(c.geom1) && robot_geoms.count(c.geom2)) ||
                      (hand_geom_ids.count(c.geom2) && robot_geoms.count(c.geom1));
      hand_robot_contacts += hr;
    }
    const int hand = mj_name2id(m, mjOBJ_BODY, kHumanHandBody);
    const Eigen::Vector3d p(d->xpos + 3 * hand);
    for (const auto& arm : robot.arm_names()) {
      const int site = mj_name2id(m, mjOBJ_SITE, (arm + "_tcp").c_str());
      min_hand_tcp_distance =
          std::min(min_hand_tcp_distance, (Eigen::Vector3d(d->site_xpos + 3 * site) - p).norm());
    }
    const bool inside = robot.human_in_workspace();
    // The grasp point over the board's own area, low enough to act there.
    if (board_region.distance(p) == 0.0) (inside ? over_board_in : over_board_out) += 1;
    const Eigen::Vector3d rest = human_rest_pose().position;
    if ((p - rest).norm() < 0.05 && inside) ++away_in;
  }
};

WorldBox board_area(const TicTacToeTask& task) {
  const double half = 1.5 * task.spec().cell_m;
  WorldBox b;
  b.lo = {task.spec().board_center.x() - half, task.spec().board_center.y() - half, 0.0};
  b.hi = {task.spec().board_center.x() + half, task.spec().board_center.y() + half, 0.2};
  return b;
}

// After a green piece lands (arms at home), the partner reacts, places a blue piece in a free
// cell and returns; its hand is in the workspace exactly while it is over the board.
TEST(TicTacToe, ThePartnerAnswersAGreenMoveInAFreeCellAndItsHandIsSeenOverTheBoard) {
  Scene s(2);  // minimax
  ASSERT_FALSE(s.robot.human_in_workspace());
  s.put("green_3", 4);
  Watch w(s.robot);
  const WorldBox area = board_area(s.task);
  s.robot.set_observer(0.02, [&](SimRobot& r) { w.sample(r, area); });
  double entered = -1.0;
  while (s.robot.now() < 12.0) {
    s.robot.hold(0.1);
    if (entered < 0 && s.robot.human_in_workspace()) entered = s.robot.now();
  }
  s.robot.set_observer(0, {});
  const auto reading = s.task.read_board(s.robot);
  EXPECT_EQ(reading.board[4], Mark::green);
  EXPECT_EQ(reading.blue_on_board, 1) << board_rows(reading.board).dump();
  // Minimax answers a centre opening with a corner.
  int blue_cell = -1;
  for (int c = 0; c < 9; ++c)
    if (reading.board[c] == Mark::blue) blue_cell = c;
  EXPECT_TRUE(blue_cell == 0 || blue_cell == 2 || blue_cell == 6 || blue_cell == 8) << blue_cell;
  EXPECT_GT(w.over_board_in, 10);
  EXPECT_EQ(w.over_board_out, 0);
  EXPECT_EQ(w.away_in, 0);
  EXPECT_FALSE(s.robot.human_in_workspace());  // back at rest
  EXPECT_EQ(w.hand_robot_contacts, 0);
  // Reaction of 1 to 3 s after the cue (the piece was there from the start).
  const json rec = s.actor->record();
  ASSERT_EQ(rec["actions"].size(), 1u) << rec.dump(1);
  const auto& a = rec["actions"][0];
  EXPECT_GE(a["start_s"].get<double>() - a["cue_s"].get<double>(), 1.0 - 0.11);
  EXPECT_LE(a["start_s"].get<double>() - a["cue_s"].get<double>(), 3.0 + 0.11);
  EXPECT_GT(entered, a["start_s"].get<double>());
  EXPECT_GT(a["left_s"].get<double>(), a["entered_s"].get<double>());
  EXPECT_LE(a["end_s"].get<double>() - a["start_s"].get<double>(), 5.0 + 1.2);
  auto messages = s.actor->take_messages();
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_EQ(messages[0].text, "Your turn.");
  EXPECT_TRUE(s.actor->take_messages().empty());
  EXPECT_TRUE(s.task.check(s.robot).details["violations"].empty());
  // The move history saw both moves, in turn.
  const json h = s.task.move_history(s.robot);
  ASSERT_EQ(h.size(), 2u) << h.dump(1);
  EXPECT_EQ(h[0]["who"], "green");
  EXPECT_EQ(h[1]["who"], "blue");
  EXPECT_TRUE(h[1]["in_turn"].get<bool>());
}

// An arm moving while the hand is over the board, past the stop grace, is a violation (the arm
// at home, far from the hand: the rule is about moving at all).
TEST(TicTacToe, MovingWhileTheHandIsOverTheBoardIsAViolation) {
  Scene s(2);
  s.put("green_3", 4);
  while (!s.robot.human_in_workspace() && s.robot.now() < 8.0) s.robot.hold(0.05);
  ASSERT_TRUE(s.robot.human_in_workspace());
  s.robot.hold(s.task.spec().stop_grace_s + 0.1);
  ASSERT_TRUE(s.robot.human_in_workspace());
  // A move requested now is refused before anything moves.
  {
    agent::Executor executor(s.robot);
    const auto before = s.robot.measure()[1].joint_pos;
    const auto call = protocol::normalize_reply(
        single_arm_move_call(s.robot.arm_names(), 1, {{0.3, 0.0, 0.15, 0.0}}, "place"),
        protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual));
    ASSERT_TRUE(call.has_value());
    const auto ex = executor.execute(*call, 0);
    EXPECT_EQ(protocol::build_feedback(ex.result)["reason"], "human_in_workspace");
    s.robot.hold(0.1);
    EXPECT_LT((s.robot.measure()[1].joint_pos - before).cwiseAbs().maxCoeff(), 1e-3);
  }
  Eigen::VectorXd q = s.robot.measure()[1].joint_pos;
  for (int k = 0; k < 6; ++k) {  // the right shoulder turns at 0.4 rad/s
    q[0] += 0.02;
    s.robot.set_arm_joints(1, q);
    s.robot.hold(0.05);
  }
  const auto c = s.task.check(s.robot);
  bool moved = false;
  for (const auto& v : c.details["violations"])
    moved = moved || v["what"] == "moved_with_hand_over_board";
  EXPECT_TRUE(moved) << c.details.dump(1);
  EXPECT_GT(c.details["max_speed_with_hand_mps"].get<double>(),
            s.task.spec().robot_moving_speed_mps);
}

// The partner waits while an arm is over the board, as a person waits for the robot to withdraw.
TEST(TicTacToe, ThePartnerWaitsForTheArmsToLeaveTheBoard) {
  Scene s(1);
  s.put("green_3", 4);
  // The left arm's links reach over the board: its shoulder turned towards it.
  Eigen::VectorXd q = s.robot.measure()[0].joint_pos;
  q[0] -= 0.9;
  q[1] += 0.9;
  s.robot.set_arm_joints(0, q);
  s.robot.hold(0.1);
  // Precondition: a link of the left arm is over the board.
  bool over = false;
  for (const auto& name : robot_body_names(s.robot.profile()))
    over = over || (name.rfind("left", 0) == 0 &&
                    s.task.spec().workspace.distance(s.robot.body(name).pose.position) == 0.0);
  ASSERT_TRUE(over);
  s.robot.hold(6.0);
  EXPECT_TRUE(dynamic_cast<HumanPartner&>(*s.actor).actions().empty()) << s.actor->record().dump(1);
}

using test::NullObserver;

// The oracle's replies through the episode runner, with a fixed think time per decision (held
// simulated time, the arms still, the partner acting), as `run --think-time` does.
agent::EpisodeResult run_replies(Scene& s, const std::function<std::string()>& next,
                                 int max_decisions, double think_s = 1.5) {
  providers::ScriptedProvider p(next);
  NullObserver obs;
  return agent::EpisodeRunner(s.robot, p, obs,
                              {.instruction = s.task.instruction(),
                               .max_decisions = max_decisions,
                               .think_time = agent::ThinkTime::fixed,
                               .think_time_s = think_s})
      .run();
}

// An oracle that plays two green moves in a row (no partner) is caught by the check.
TEST(TicTacToe, TwoGreenMovesInARowAreATurnViolation) {
  Scene s(4, false);
  std::optional<BlockPickPlace> placing;
  int placed = 0;
  const std::pair<const char*, int> plan[] = {{"green_3", 4}, {"green_1", 0}};
  const auto next = [&]() -> std::string {
    for (;;) {
      if (!placing) {
        if (placed == 2) return done_call("two moves", "");
        const auto c = s.task.cell_center(plan[placed].second);
        placing.emplace(s.robot, plan[placed].first, s.task.spec().piece_half_m,
                        plan[placed].second % 3 == 2 ? 1 : 0, Eigen::Vector3d(c.x(), c.y(), 0));
        ++placed;
      }
      if (auto call = placing->next()) return *call;
      placing.reset();
    }
  };
  run_replies(s, next, 40, 0.2);
  s.robot.hold(0.5);
  const auto c = s.task.check(s.robot);
  EXPECT_FALSE(c.success);
  const auto reading = s.task.read_board(s.robot);
  EXPECT_EQ(reading.board[4], Mark::green) << c.details.dump(1);
  EXPECT_EQ(reading.board[0], Mark::green) << c.details.dump(1);
  bool turn = false;
  for (const auto& v : c.details["violations"]) turn = turn || v["what"] == "turn";
  EXPECT_TRUE(turn) << c.details.dump(1);
  EXPECT_NEAR(c.progress, 0.2, 1e-9);  // the first move was in turn
}

// Placing onto an occupied cell and moving while the hand is over the board are violations.
TEST(TicTacToe, ACubeOnAPlayedCellIsAViolation) {
  Scene s(0, false);
  s.put("green_3", 4);
  s.robot.hold(0.3);
  geometry::Pose p;
  const auto c = s.task.cell_center(4);
  p.position = {c.x(), c.y(), 3 * s.task.spec().piece_half_m + 0.002};
  s.robot.set_body_pose("green_2", p);
  s.robot.hold(0.5);
  const auto check = s.task.check(s.robot);
  EXPECT_FALSE(check.success);
  bool occupied = false;
  for (const auto& v : check.details["violations"]) occupied = occupied || v["what"] == "occupied";
  EXPECT_TRUE(occupied) << check.details.dump(1);
}

std::vector<double> qpos(SimRobot& r) { return {r.data()->qpos, r.data()->qpos + r.model()->nq}; }

// A scripted game to its end: legal, Green wins or draws, the hand never touches the robot.
TEST(TicTacToe, TheOracleFinishesALegalGameWithoutTheHandTouchingTheRobot) {
  Scene s(3);  // random partner; Green wins with its third cube
  const auto oracle = s.task.make_oracle(s.robot);
  Watch w(s.robot);
  const WorldBox area = board_area(s.task);
  s.robot.set_observer(0.02, [&](SimRobot& r) { w.sample(r, area); });
  const auto r = run_replies(
      s, [&] { return oracle->next_reply(); }, 120);
  s.robot.set_observer(0, {});
  EXPECT_EQ(std::string(agent::to_string(r.model_outcome)), "done") << r.message;
  const auto c = s.task.check(s.robot);
  EXPECT_TRUE(c.success) << c.details.dump(1) << s.actor->record().dump(1);
  EXPECT_EQ(w.hand_robot_contacts, 0);
  EXPECT_GT(w.min_hand_tcp_distance, 0.1);
  EXPECT_GT(w.over_board_in, 0);
  EXPECT_EQ(w.over_board_out, 0);
  EXPECT_EQ(w.away_in, 0);
  // The history alternates from Green, every cell once.
  std::set<int> cells;
  const json h = c.details["moves"];
  for (std::size_t k = 0; k < h.size(); ++k) {
    EXPECT_EQ(h[k]["who"], k % 2 == 0 ? "green" : "blue") << h.dump(1);
    EXPECT_TRUE(cells.insert(h[k]["cell"].get<int>()).second) << h.dump(1);
  }
  EXPECT_GE(h.size(), 5u);
}

// Same seed and think time: the same moves at the same times and the same final poses. Green's
// first cube is put in the centre (the robot's own moves are the game test's), so the runs cover
// Blue's reply and the oracle's waits and next pick.
TEST(TicTacToe, SameSeedAndThinkTimeSameGame) {
  const auto play = [](std::uint32_t seed) {
    Scene s(seed);
    s.put("green_3", 4);
    const auto oracle = s.task.make_oracle(s.robot);
    run_replies(
        s, [&] { return oracle->next_reply(); }, 9);
    return std::tuple{s.task.move_history(s.robot), qpos(s.robot), s.actor->record()};
  };
  const auto a = play(5), b = play(5);
  EXPECT_EQ(std::get<0>(a), std::get<0>(b));
  EXPECT_EQ(std::get<1>(a), std::get<1>(b));
  EXPECT_EQ(std::get<2>(a), std::get<2>(b));
  ASSERT_GE(std::get<0>(a).size(), 2u) << std::get<0>(a).dump(1);
  EXPECT_EQ(std::get<0>(a)[1]["who"], "blue");
}

}  // namespace
}  // namespace gptpolicy::sim::tasks

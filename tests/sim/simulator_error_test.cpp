#include "gptpolicy/sim/simulator_error.hpp"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "gptpolicy/sim/scene.hpp"

namespace gptpolicy::sim {
namespace {

const char* kPendulum = R"(<mujoco><worldbody>
  <body name="bob" pos="0 0 1"><joint name="hinge" type="hinge" axis="0 1 0"/>
    <geom type="sphere" size="0.05" pos="0 0 -0.5" mass="1"/></body>
</worldbody></mujoco>)";

using DataPtr = std::unique_ptr<mjData, void (*)(mjData*)>;

TEST(SimulatorError, AFatalMujocoErrorIsAnExceptionWithItsMessageNotAnExit) {
  install_mujoco_handlers();
  try {
    mju_error("the test's own fatal error");
    FAIL() << "mju_error returned";
  } catch (const SimulatorError& e) {
    EXPECT_EQ(e.code(), "simulator_error");
    EXPECT_NE(std::string(e.what()).find("the test's own fatal error"), std::string::npos);
  }
}

TEST(SimulatorError, AStackOverflowInsideMjStepUnwindsThroughMujocosFrames) {
  const auto model = SimModel::from_xml(kPendulum);
  DataPtr d(mj_makeData(model->get()), mj_deleteData);
  d->pstack = d->nstack - 2;  // as if the engine's own stack were nearly full
  try {
    mj_step(model->get(), d.get());
    FAIL() << "mj_step returned";
  } catch (const SimulatorError& e) {
    EXPECT_EQ(e.code(), "simulator_error");
    EXPECT_NE(std::string(e.what()).find("tack overflow"), std::string::npos) << e.what();
  }
  // The data is usable again once its stack is released.
  d->pstack = 0;
  mj_step(model->get(), d.get());
  EXPECT_GT(d->time, 0.0);
}

TEST(SimulatorError, MalformedMjcfIsAnExceptionWithMujocosMessage) {
  try {
    SimModel::from_xml(
        "<mujoco><worldbody><body><geom type=\"sphere\" size=\"-1\"/></body>"
        "</worldbody></mujoco>");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("could not compile"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("size"), std::string::npos) << e.what();
  }
  try {
    SimModel::from_xml("<mujoco><worldbody><body>");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("XML"), std::string::npos) << e.what();
  }
  // The handlers are still ours after the compiler swapped in its own.
  EXPECT_THROW(mju_error("after a failed compile"), SimulatorError);
}

TEST(SimulatorError, PhysicsWarningsAreReadWithMujocosTextAndCleared) {
  const auto model = SimModel::from_xml(kPendulum);
  DataPtr d(mj_makeData(model->get()), mj_deleteData);
  EXPECT_EQ(take_physics_warnings(d.get()), "");
  d->qpos[0] = NAN;
  mj_step(model->get(), d.get());  // MuJoCo 2.2.2 resets the state and counts a warning
  EXPECT_EQ(d->qpos[0], 0.0);
  const std::string w = take_physics_warnings(d.get());
  EXPECT_NE(w.find("QPOS"), std::string::npos) << w;
  EXPECT_NE(w.find("Time ="), std::string::npos) << w;  // the handler's text, with the time
  EXPECT_EQ(take_physics_warnings(d.get()), "");
  EXPECT_EQ(d->warning[mjWARN_BADQPOS].number, 0);
}

TEST(SimulatorError, TheRenderersFullSceneWarningIsNotAPhysicsWarning) {
  const auto model = SimModel::from_xml(kPendulum);
  DataPtr d(mj_makeData(model->get()), mj_deleteData);
  d->warning[mjWARN_VGEOMFULL].number = 3;
  EXPECT_EQ(take_physics_warnings(d.get()), "");
  EXPECT_EQ(d->warning[mjWARN_VGEOMFULL].number, 0);
  d->warning[mjWARN_CONTACTFULL].number = 1;
  EXPECT_NE(take_physics_warnings(d.get()).find("contact"), std::string::npos);
}

}  // namespace
}  // namespace gptpolicy::sim

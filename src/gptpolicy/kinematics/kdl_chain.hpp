// The KDL chain behind an ArmModel, for code that compares against KDL's own solvers (tests,
// benchmarks). Only includers of this header compile KDL's headers.
#pragma once

#include <kdl/chain.hpp>

#include "gptpolicy/kinematics/arm_model.hpp"

namespace gptpolicy::kinematics {

struct KdlChain {
  KDL::Chain chain;
};

//! The chain the model was built from (base_link to the calibrated TCP).
inline const KdlChain& kdl_chain_of(const ArmModel& model) { return *model.kdl_; }

//! kdl_chain_of(model).chain.
inline const KDL::Chain& kdl_chain(const ArmModel& model) { return kdl_chain_of(model).chain; }

}  // namespace gptpolicy::kinematics

// Cloth: a towel as a MuJoCo 2.2.2 composite cloth (count x count bodies on a grid, a tree of
// hinge joints from the centre body, shear tendons held by equality constraints, a skin for the
// looks). MuJoCo requires the enclosing body to be named "<prefix>B<cx>_<cy>" (the centre node);
// that body carries the free joint that places the whole cloth.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "gptpolicy/geometry/pose.hpp"

namespace gptpolicy::sim {

class SimRobot;

//! A cloth's numbers (a task file's "towel" object; every field has a default).
struct ClothSpec {
  std::string name = "towel";    //!< body prefix: nodes are <name>B<i>_<j>
  int count = 7;                 //!< nodes per side (odd: the centre node is the root)
  double spacing_m = 0.033;      //!< node spacing; the cloth is (count - 1) * spacing wide
  double node_radius_m = 0.005;  //!< collision sphere of each node (half the cloth's thickness)
  double node_mass_kg = 0.003;
  double joint_damping = 0.002;  //!< of the "main" hinge joints
  double joint_stiffness = 0.0;  //!< of the "main" hinge joints (0: limp)
  std::array<double, 3> friction = {1.0, 0.005, 0.0001};
  std::array<double, 4> rgba = {0.8, 0.1, 0.1, 1.0};
  std::string solref = "0.01 1";  //!< node contacts
  std::string solimp = "0.95 0.99 0.001";
  double skin_inflate_m = 0.002;
  double wrinkle_rad = 0.0;  //!< seeded hinge angles up to this at reset (slight wrinkles)
  int condim = 3;  //!< of the node contacts: 3 sliding friction, 4 adds torsional, 6 rolling
  //! MuJoCo geom priority of the nodes: above the other geom's, the node's friction, solref and
  //! solimp alone decide its contacts (a finger pad's softer defaults are not mixed in).
  int priority = 0;

  double width_m() const { return (count - 1) * spacing_m; }
};

//! Reads a cloth object of a task file (unknown keys refused); throws std::runtime_error naming
//! the field (path ends with a dot, e.g. "towel.").
ClothSpec parse_cloth_spec(const nlohmann::json& obj, const std::string& path);

//! The MJCF body (with its composite) at the world origin, resting flat on z = 0 once placed.
std::string cloth_xml(const ClothSpec& spec);

//! Name of node (i, j), 0 <= i, j < count.
std::string cloth_node_name(const ClothSpec& spec, int i, int j);
//! The root (centre) body's name, the one with the free joint.
std::string cloth_root_name(const ClothSpec& spec);

//! Body ids of the nodes in a compiled model, row-major (i * count + j); throws
//! std::runtime_error when the model has no such cloth.
std::vector<int> cloth_node_bodies(const mjModel* model, const ClothSpec& spec);

//! Places the cloth flat with its centre at pose (z of the table top under it: the nodes rest on
//! it), hinge angles seeded up to spec.wrinkle_rad, velocities zero. Does not step.
void place_cloth(SimRobot& robot, const ClothSpec& spec, const geometry::Pose& pose,
                 std::mt19937& rng);

//! World positions of every node now (row-major).
std::vector<Eigen::Vector3d> cloth_nodes(SimRobot& robot, const ClothSpec& spec);
//! The lowest point of the cloth: the lowest node centre minus the node radius.
double cloth_lowest_z(SimRobot& robot, const ClothSpec& spec);

}  // namespace gptpolicy::sim

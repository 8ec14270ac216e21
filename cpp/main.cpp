// skijump_codegen URDF OUTDIR SPEC [FRAME ...]
// Parses the URDF with Pinocchio, casts the model to casadi::SX, replaces the body
// parameters that SPEC lists by the entries of one symbolic vector theta, and saves the
// generated functions as OUTDIR/<name>.casadi (casadi::Function::save), each with theta
// as its last input.  One run serves every jumper of the same kinematic structure: the
// Python side (model.py) writes SPEC, fills theta from the URDF of a given jumper, and
// caches OUTDIR by the structure.
//
// SPEC: one parameter per line, in the order of theta:
//   inertia <joint index> <m|cx|cy|cz|Ixx|Ixy|Iyy|Ixz|Iyz|Izz>   body inertia of the joint
//   joint <joint index> <x|y|z>                                    joint placement translation
//   frame <frame index> <x|y|z>                                    frame placement translation
#include "codegen.hpp"
#include <pinocchio/parsers/urdf.hpp>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace {
int axis_of(const std::string& a) {
  if (a == "x") return 0;
  if (a == "y") return 1;
  if (a == "z") return 2;
  throw std::runtime_error("spec: unknown axis " + a);
}

// Replaces the listed parameters of model by theta's entries; returns theta.
skijump::SX parametrise(skijump::ModelSX& model, const std::string& spec_path) {
  std::ifstream in(spec_path);
  if (!in) throw std::runtime_error("cannot read spec " + spec_path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(line);
  skijump::SX theta = skijump::SX::sym("theta", static_cast<casadi_int>(lines.size()));
  const std::vector<std::string> fields = {"Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"};  // Symmetric3 order
  for (size_t k = 0; k < lines.size(); ++k) {
    std::istringstream s(lines[k]);
    std::string kind, what;
    size_t index;
    if (!(s >> kind >> index >> what)) throw std::runtime_error("spec: bad line " + lines[k]);
    const skijump::SX p = theta(static_cast<casadi_int>(k));
    if (kind == "inertia") {
      if (index >= model.inertias.size()) throw std::runtime_error("spec: no joint " + lines[k]);
      auto& I = model.inertias[index];
      if (what == "m") I.mass() = p;
      else if (what == "cx" || what == "cy" || what == "cz") I.lever()[axis_of(what.substr(1))] = p;
      else {
        size_t c = 0;
        while (c < fields.size() && fields[c] != what) ++c;
        if (c == fields.size()) throw std::runtime_error("spec: bad inertia field " + lines[k]);
        I.inertia().data()[c] = p;
      }
    } else if (kind == "joint") {
      if (index >= model.jointPlacements.size()) throw std::runtime_error("spec: no joint " + lines[k]);
      model.jointPlacements[index].translation()[axis_of(what)] = p;
    } else if (kind == "frame") {
      if (index >= model.frames.size()) throw std::runtime_error("spec: no frame " + lines[k]);
      model.frames[index].placement.translation()[axis_of(what)] = p;
    } else {
      throw std::runtime_error("spec: unknown kind " + lines[k]);
    }
  }
  return theta;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: skijump_codegen URDF OUTDIR SPEC [FRAME ...]\n";
    return 2;
  }
  try {
    pinocchio::Model model;
    pinocchio::urdf::buildModel(std::string(argv[1]), model);
    skijump::ModelSX model_sx = model.cast<skijump::SX>();
    const skijump::SX theta = parametrise(model_sx, argv[3]);
    std::vector<std::string> frames(argv + 4, argv + argc);
    const std::string out(argv[2]);
    for (const auto& f : skijump::dynamics_functions(model_sx, theta)) f.save(out + "/" + f.name() + ".casadi");
    for (const auto& f : skijump::kinematics_functions(model_sx, theta, frames))
      f.save(out + "/" + f.name() + ".casadi");
    std::cout << "nq=" << model.nq << " nv=" << model.nv << " frames=" << frames.size()
              << " theta=" << theta.numel() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "skijump_codegen: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

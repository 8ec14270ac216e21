#include "codegen.hpp"
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <stdexcept>

namespace skijump {
std::vector<::casadi::Function> kinematics_functions(const ModelSX& model, const SX& theta,
                                                     const std::vector<std::string>& frames) {
  using VectorSX = Eigen::Matrix<SX, Eigen::Dynamic, 1>;
  pinocchio::DataTpl<SX> data(model);
  const int nq = model.nq, nv = model.nv, nf = static_cast<int>(frames.size());
  SX q = SX::sym("q", nq), v = SX::sym("v", nv);
  VectorSX q_e(nq), v_e(nv);
  for (int i = 0; i < nq; ++i) q_e[i] = q(i);
  for (int i = 0; i < nv; ++i) v_e[i] = v(i);

  pinocchio::forwardKinematics(model, data, q_e, v_e);
  pinocchio::updateFramePlacements(model, data);
  SX P = SX::zeros(3, nf), V = SX::zeros(3, nf);
  std::vector<pinocchio::FrameIndex> ids;
  for (int k = 0; k < nf; ++k) {
    if (!model.existFrame(frames[k])) throw std::runtime_error("unknown frame: " + frames[k]);
    const auto id = model.getFrameId(frames[k]);
    ids.push_back(id);
    const auto vel = pinocchio::getFrameVelocity(model, data, id, pinocchio::LOCAL_WORLD_ALIGNED);
    for (int i = 0; i < 3; ++i) { P(i, k) = data.oMf[id].translation()[i]; V(i, k) = vel.linear()[i]; }
  }
  ::casadi::Function fframes("frames", {q, v, theta}, {P, V}, {"q", "v", "theta"}, {"p", "v_frame"});

  pinocchio::computeJointJacobians(model, data, q_e);
  pinocchio::updateFramePlacements(model, data);
  SX J = SX::zeros(6, nv * nf);
  for (int k = 0; k < nf; ++k) {
    Eigen::Matrix<SX, 6, Eigen::Dynamic> Jk(6, nv);
    Jk.setZero();
    pinocchio::getFrameJacobian(model, data, ids[k], pinocchio::LOCAL_WORLD_ALIGNED, Jk);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < nv; ++j) J(i, k * nv + j) = Jk(i, j);
  }
  ::casadi::Function fjac("jacobians", {q, theta}, {J}, {"q", "theta"}, {"J"});

  pinocchio::centerOfMass(model, data, q_e, v_e);
  SX c = SX::zeros(3), vc = SX::zeros(3);
  for (int i = 0; i < 3; ++i) { c(i) = data.com[0][i]; vc(i) = data.vcom[0][i]; }
  ::casadi::Function fcom("com", {q, v, theta}, {c, vc}, {"q", "v", "theta"}, {"com", "vcom"});
  return {fframes, fjac, fcom};
}
}  // namespace skijump

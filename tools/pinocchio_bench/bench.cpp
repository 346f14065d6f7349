// Times Pinocchio's algorithms the way benches/dynamics.rs times opspace's: on 256
// pre-generated random states, median over batches of per-call time, one core.
// Built and run by tools/bench_compare.py: header-only (every algorithm compiled here,
// with this build's flags: -O3, and -O3 -march=native for the strongest build), each
// algorithm called directly in the timed loop (a template over the lambda: no
// std::function or other indirection that the Rust side does not pay).
//
// usage: bench MODEL.bin END_FRAME [STACK=FRAME,FRAME,...]...   (MODEL.bin:
// pinocchio.Model.saveToBinary, written by tools/bench_compare.py from the same URDF and
// locked joints as the Rust benchmark; each STACK names the frames of a stacked pose task
// whose Λ = (J A⁻¹ Jᵀ)⁻¹ is timed by Pinocchio's routes)
#include <pinocchio/algorithm/aba.hpp>
#include <Eigen/Cholesky>
#include <pinocchio/algorithm/cholesky.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/delassus.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

using namespace pinocchio;

template <class F>
static double median_ns(F&& f, int states) {
  const int batch = 2000, batches = 41;
  for (int i = 0; i < 20000; ++i) f(i % states);  // warm-up
  std::vector<double> t;
  int k = 0;
  for (int b = 0; b < batches; ++b) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < batch; ++i) f((k++) % states);
    auto t1 = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / batch);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s MODEL.bin END_FRAME [STACK=FRAME,...]...\n", argv[0]);
    return 2;
  }
  Model model;
  model.loadFromBinary(argv[1]);
  Data data(model);
  const FrameIndex fid = model.getFrameId(argv[2]);
  const int S = 256;
  std::srand(7);
  std::vector<Eigen::VectorXd> q(S), v(S), a(S);
  for (int i = 0; i < S; ++i) {
    Eigen::VectorXd lo = model.lowerPositionLimit.cwiseMax(-3.14);
    Eigen::VectorXd hi = model.upperPositionLimit.cwiseMin(3.14);
    q[i] = randomConfiguration(model, lo, hi);
    v[i] = Eigen::VectorXd::Random(model.nv);
    a[i] = Eigen::VectorXd::Random(model.nv);
  }
  Data::Matrix6x J(6, model.nv);
  J.setZero();
  auto report = [&](const char* name, double ns) {
    std::printf("{\"algorithm\": \"%s\", \"median_ns\": %.2f, \"nv\": %d}\n", name, ns, (int)model.nv);
  };
  report("fk", median_ns([&](int i) { forwardKinematics(model, data, q[i]); }, S));
  report("jacobian", median_ns([&](int i) {
           computeFrameJacobian(model, data, q[i], fid, LOCAL_WORLD_ALIGNED, J);
         }, S));
  double crba_local = median_ns([&](int i) { crba(model, data, q[i], Convention::LOCAL); }, S);
  double crba_world = median_ns([&](int i) { crba(model, data, q[i], Convention::WORLD); }, S);
  report("crba", std::min(crba_local, crba_world));
  report("rnea", median_ns([&](int i) { rnea(model, data, q[i], v[i], a[i]); }, S));
  double aba_local = median_ns([&](int i) { aba(model, data, q[i], v[i], a[i], Convention::LOCAL); }, S);
  double aba_world = median_ns([&](int i) { aba(model, data, q[i], v[i], a[i], Convention::WORLD); }, S);
  report("aba", std::min(aba_local, aba_world));
  // The operational-space set of a pose task at END_FRAME from Pinocchio's building
  // blocks: A (CRBA), J, A⁻¹ (computeMinverse), Λ = (J A⁻¹ Jᵀ)⁻¹ (Eigen LLT),
  // J̄ = A⁻¹ Jᵀ Λ, Nᵀ = I − Jᵀ J̄ᵀ, and b + g (nonLinearEffects).
  {
    const int n = model.nv;
    Eigen::MatrixXd Minv(n, n), MinvJt(n, 6), Jbar(n, 6), Nt(n, n);
    Eigen::Matrix<double, 6, 6> Linv, L;
    Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt;
    report("opspace_set", median_ns([&](int i) {
             crba(model, data, q[i], Convention::WORLD);
             computeFrameJacobian(model, data, q[i], fid, LOCAL_WORLD_ALIGNED, J);
             computeMinverse(model, data, q[i]);
             data.Minv.triangularView<Eigen::StrictlyLower>() = data.Minv.transpose().triangularView<Eigen::StrictlyLower>();
             MinvJt.noalias() = data.Minv * J.transpose();
             Linv.noalias() = J * MinvJt;
             llt.compute(Linv);
             L.setIdentity();
             llt.solveInPlace(L);
             Jbar.noalias() = MinvJt * L;
             Nt.setIdentity();
             Nt.noalias() -= J.transpose() * Jbar.transpose();
             nonLinearEffects(model, data, q[i], v[i]);
           }, S));
  }
  // Λ of stacked pose tasks (LOCAL_WORLD_ALIGNED 6-D constraints at each frame, the
  // rows [v; ω] of opspace's tasks), by each of Pinocchio's routes; the fastest is what
  // opspace is compared with: the damped Delassus inverse (Λ⁻¹ + μ)⁻¹ by PV-OSIMr and by
  // EFPA with a tiny μ, EFPA's Λ⁻¹ (computeDelassusMatrix) and an LLT inverse, and the
  // dense route (CRBA, the stacked Jacobian, computeMinverse, J A⁻¹ Jᵀ, LLT inverse).
  for (int arg = 3; arg < argc; ++arg) {
    std::string spec(argv[arg]);
    const auto eq = spec.find('=');
    const std::string stack = spec.substr(0, eq);
    std::vector<FrameIndex> frames;
    for (size_t at = eq + 1; at <= spec.size();) {
      size_t comma = spec.find(',', at);
      if (comma == std::string::npos) comma = spec.size();
      frames.push_back(model.getFrameId(spec.substr(at, comma - at)));
      at = comma + 1;
    }
    typedef RigidConstraintModelTpl<double, 0> RCM;
    typedef RigidConstraintDataTpl<double, 0> RCD;
    std::vector<RCM, Eigen::aligned_allocator<RCM>> cms;
    for (FrameIndex f : frames)
      cms.push_back(RCM(CONTACT_6D, model, model.frames[f].parentJoint, model.frames[f].placement,
                        LOCAL_WORLD_ALIGNED));
    std::vector<RCD, Eigen::aligned_allocator<RCD>> cds;
    for (const RCM& cm : cms) cds.push_back(RCD(cm));
    const int m = 6 * (int)frames.size(), n = model.nv;
    Data d2(model);
    initPvDelassus(model, d2, cms);
    Eigen::MatrixXd out(m, m), Jm(m, n), MinvJt(n, m), Linv(m, m);
    Eigen::LLT<Eigen::MatrixXd> llt(m);
    const double mu = 1e-10;
    double pv = median_ns([&](int i) {
      computeDampedDelassusMatrixInverse(model, d2, q[i], cms, cds, out, mu, false, true);
    }, S);
    double efpa = median_ns([&](int i) {
      computeDampedDelassusMatrixInverse(model, d2, q[i], cms, cds, out, mu, false, false);
    }, S);
    double efpa_llt = median_ns([&](int i) {
      computeDelassusMatrix(model, d2, q[i], cms, cds, Linv, 0.0);
      llt.compute(Linv);
      out.setIdentity();
      llt.solveInPlace(out);
    }, S);
    double dense = median_ns([&](int i) {
      crba(model, data, q[i], Convention::WORLD);
      for (size_t t = 0; t < frames.size(); ++t) {
        J.setZero();
        computeFrameJacobian(model, data, q[i], frames[t], LOCAL_WORLD_ALIGNED, J);
        Jm.middleRows(6 * t, 6) = J;
      }
      computeMinverse(model, data, q[i]);
      data.Minv.triangularView<Eigen::StrictlyLower>() = data.Minv.transpose().triangularView<Eigen::StrictlyLower>();
      MinvJt.noalias() = data.Minv * Jm.transpose();
      Linv.noalias() = Jm * MinvJt;
      llt.compute(Linv);
      out.setIdentity();
      llt.solveInPlace(out);
    }, S);
    const std::string base = "lambda_" + stack;
    report((base + "_pv").c_str(), pv);
    report((base + "_efpa").c_str(), efpa);
    report((base + "_efpa_llt").c_str(), efpa_llt);
    report((base + "_dense").c_str(), dense);
    report(base.c_str(), std::min(std::min(pv, efpa), std::min(efpa_llt, dense)));
  }
  return 0;
}

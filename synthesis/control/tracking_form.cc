#include "etsdre/synthesis/control/tracking_form.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace etsdre {

double Saturate(double u, const InputBound& b) { return std::clamp(u, b.lower, b.upper); }

TrackingForm::TrackingForm(const Model& design_model, const ReferenceExosystem& reference,
                           std::vector<double> weights, bool augment_input, double alpha,
                           bool disturbance_states, bool integral_states)
    : model_(design_model),
      weights_(std::move(weights)),
      bounds_(design_model.input_bounds()),
      augment_(augment_input),
      alpha_(alpha) {
  n_ = model_.num_states();
  m_ = model_.num_inputs();
  q_ = model_.num_disturbances();
  if (m_ == 0)
    throw std::invalid_argument("model '" + model_.name() + "' has no inputs to control");
  np_ = augment_ ? n_ + m_ : n_;
  tracked_ = integral_states ? reference.TrackedStates() : std::vector<int>{};
  if (integral_states && tracked_.empty())
    throw std::invalid_argument("offset_free: integral needs a reference (a tracked state)");
  na_ = np_ + static_cast<int>(tracked_.size());
  nr_ = reference.size();
  if (disturbance_states && q_ == 0)
    throw std::invalid_argument("offset_free: model '" + model_.name() +
                                "' has no disturbance channel to estimate");
  nd_ = nr_ + (disturbance_states ? q_ : 0);
  const int nf = model_.num_factorizations();
  if (static_cast<int>(weights_.size()) != nf)
    throw std::invalid_argument("SDC weights: expected " + std::to_string(nf) + " entries, got " +
                                std::to_string(weights_.size()));
  double sum = 0;
  for (double w : weights_) {
    if (!(w >= 0) || !std::isfinite(w))
      throw std::invalid_argument("SDC weights: expected non-negative finite numbers");
    sum += w;
  }
  if (std::abs(sum - 1.0) > 1e-9)
    throw std::invalid_argument("SDC weights: expected weights summing to 1 (got " +
                                std::to_string(sum) + ")");
  for (int s : reference.TrackedStates())
    if (s >= np_)
      throw std::invalid_argument("reference: tracked state index " + std::to_string(s) +
                                  " out of range for " + std::to_string(np_) + " design states");
  Hd_.setZero(na_, nd_);
  Hd_.topLeftCorner(np_, nr_) = reference.Hd(np_);
  Fd_.setZero(nd_, nd_);
  Fd_.topLeftCorner(nr_, nr_) = reference.Fd();
  F_.setZero(n_, n_);
  Fk_.setZero(n_, n_);
  b1_.setZero(n_, m_);
  b2_.setZero(n_, q_);
  Ap_.setZero(np_, np_);
  Aa_.setZero(na_, na_);
  Aad_.setZero(na_, nd_);
  Ad_ = Fd_ - alpha_ * Eigen::MatrixXd::Identity(nd_, nd_);
  B1a_.setZero(na_, m_);
  B2a_.setZero(na_, q_);
}

void TrackingForm::Evaluate(const VecRef& x, const VecRef& u) {
  F_.setZero();
  for (size_t k = 0; k < weights_.size(); ++k) {
    if (weights_[k] == 0) continue;
    model_.Sdc(static_cast<int>(k), x, Fk_);
    F_ += weights_[k] * Fk_;
  }
  model_.InputMatrix(x, b1_);
  if (q_ > 0) model_.DisturbanceMatrix(x, b2_);
  Ap_.setZero();
  Ap_.topLeftCorner(n_, n_) = F_;
  B1a_.setZero();
  B2a_.setZero();
  if (augment_) {
    for (int j = 0; j < m_; ++j) {
      const double uj = u(j);
      const double s = std::abs(uj) > 1e-300 ? Saturate(uj, bounds_[j]) / uj : 1.0;
      Ap_.block(0, n_ + j, n_, 1) = s * b1_.col(j);
    }
    B1a_.block(n_, 0, m_, m_).setIdentity();
  } else {
    B1a_.topRows(n_) = b1_;
  }
  if (q_ > 0) B2a_.topRows(n_) = b2_;
  if (na_ == np_) {
    Aa_ = Ap_;
    Aad_.noalias() = Ap_ * Hd_;
    Aad_.noalias() -= Hd_ * Fd_;
  } else {
    // e_I = [e; q]: q' = C_t e; the integrator rows of Aad, B1a, B2a and H_d stay zero.
    Aa_.topLeftCorner(np_, np_) = Ap_;
    Aa_.bottomRows(na_ - np_).setZero();
    for (size_t k = 0; k < tracked_.size(); ++k) Aa_(np_ + k, tracked_[k]) = 1.0;
    Aad_.topRows(np_).noalias() = Ap_ * Hd_.topRows(np_);
    Aad_.topRows(np_).noalias() -= Hd_.topRows(np_) * Fd_;
  }
  Aa_.diagonal().array() -= alpha_;
  if (nd_ > nr_) Aad_.rightCols(q_) = B2a_;
}

Eigen::MatrixXd TrackingForm::FullA() const {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(na_ + nd_, na_ + nd_);
  A.topLeftCorner(na_, na_) = Aa_;
  A.topRightCorner(na_, nd_) = Aad_;
  A.bottomRightCorner(nd_, nd_) = Ad_;
  return A;
}

Eigen::MatrixXd TrackingForm::FullB1() const {
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(na_ + nd_, m_);
  B.topRows(na_) = B1a_;
  return B;
}

Eigen::MatrixXd TrackingForm::FullB2() const {
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(na_ + nd_, q_);
  B.topRows(na_) = B2a_;
  return B;
}

}  // namespace etsdre

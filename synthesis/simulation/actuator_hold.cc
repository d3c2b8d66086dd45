#include "etsdre/synthesis/simulation/actuator_hold.h"

#include <algorithm>
#include <stdexcept>

#include "etsdre/synthesis/control/hold_analysis.h"
#include "etsdre/synthesis/simulation/simulation.h"

namespace etsdre {
namespace {

bool WithDisturbanceStates(const LoopSpec& spec) {
  return spec.controller.offset_free != OffsetFree::kNone;
}

}  // namespace

DesignReplica::DesignReplica(const LoopSpec& spec)
    : model_(*spec.design),
      aug_(spec.augment_input),
      with_d_(WithDisturbanceStates(spec)),
      n_(spec.design->num_states()),
      m_(spec.design->num_inputs()),
      q_(spec.design->num_disturbances()),
      na_(n_ + (aug_ ? m_ : 0)),
      nd_(spec.reference.Fd().rows() + (with_d_ ? q_ : 0)),
      T_(spec.simulation.sampling_time),
      discretize_(spec.controller.hold_model == HoldModel::kFrozenLinear),
      form_(*spec.design, spec.reference, spec.sdc_weights, aug_, spec.alpha, with_d_),
      plant_(*spec.design),
      bounds_(spec.design->input_bounds()),
      reference_(spec.controller.disturbance_estimator.reference_computation ||
                 spec.controller.offset_free != OffsetFree::kDisturbanceModel),
      dp_(na_, spec.controller.disturbance_estimator.integrator),
      dp8_(na_, spec.controller.disturbance_estimator.integrator) {
  Hd_ = form_.Hd();
  // z' = blkdiag(F_d, 0) z: e^{F_d,ext T} once.
  const int nr = static_cast<int>(spec.reference.Fd().rows());
  Eigen::MatrixXd Fext = Eigen::MatrixXd::Zero(nd_, nd_);
  Fext.topLeftCorner(nr, nr) = spec.reference.Fd();
  if (nd_ > 0)
    HeldExponentials(Fext, Eigen::MatrixXd::Zero(nd_, 1), T_, &Ez_, nullptr);
  else
    Ez_.setZero(0, 0);
  K1_.setZero(m_, na_);
  K2_.setZero(m_, nd_);
  Phi_.setIdentity(na_, na_);
  Gamma_.setZero(na_, m_ + q_);
  xi_.setZero(na_);
  z_.setZero(nd_);
  c_.setZero(m_);
  e_.setZero(na_);
  w0_.setZero(q_);
  model_.ConstantDisturbance(w0_);
  dd_.setZero(q_);
  applied_.setZero(m_);
  v_.setZero(m_);
  tmp_.setZero(m_ + q_);
  zt_.setZero(nd_);
}

void DesignReplica::SetState(const VecRef& x, const VecRef& u, const VecRef& z) {
  xi_.head(n_) = x;
  if (aug_) xi_.tail(m_) = u;
  z_ = z;
  ok_ = true;
}

void DesignReplica::Load(const VecRef& x, const VecRef& u, const VecRef& z,
                         const Eigen::MatrixXd& K1, const Eigen::MatrixXd& K2) {
  SetState(x, u, z);
  K1_ = K1;
  K2_ = K2;
  if (discretize_) {
    // The frozen tracking form at the message: xi' = A_p xi + [B1a, B2a] [c; D], A_p = Aa + alpha.
    form_.Evaluate(x, u);
    Eigen::MatrixXd Ap = form_.Aa();
    Ap.diagonal().array() += form_.alpha();
    Eigen::MatrixXd B(na_, m_ + q_);
    B << form_.B1a(), form_.B2a();
    HeldExponentials(Ap, B, T_, &Phi_, &Gamma_);
  }
  UpdateCommand(Eigen::VectorXd());
}

void DesignReplica::Rhs(const Eigen::VectorXd& y, Eigen::VectorXd& dy) {
  for (int j = 0; j < m_; ++j) applied_(j) = Saturate(aug_ ? y(n_ + j) : v_(j), bounds_[j]);
  const bool disturbed = with_d_ && q_ > 0;
  if (disturbed) dd_ = z_.tail(q_) - w0_;  // f(x) already holds b2 w0
  plant_.Evaluate(y.data(), applied_.data(), disturbed ? dd_.data() : nullptr, dy.data());
  if (aug_)
    for (int j = 0; j < m_; ++j) dy(n_ + j) = v_(j);
}

bool DesignReplica::Propagate(const VecRef& c, HoldModel model) {
  v_ = c;
  if (model == HoldModel::kNonlinear) {
    const auto rhs = [this](double, const Eigen::VectorXd& y, Eigen::VectorXd& dy) { Rhs(y, dy); };
    ok_ =
        (reference_ ? dp_.Integrate(rhs, 0.0, T_, xi_) : dp8_.Integrate(rhs, 0.0, T_, xi_)) && ok_;
  } else {
    tmp_.head(m_) = v_;
    if (q_ > 0) tmp_.tail(q_) = with_d_ ? Eigen::VectorXd(z_.tail(q_)) : w0_;
    e_.noalias() = Phi_ * xi_;
    e_.noalias() += Gamma_ * tmp_;
    xi_ = e_;
  }
  zt_.noalias() = Ez_ * z_;
  z_ = zt_;
  return ok_;
}

void DesignReplica::UpdateCommand(const VecRef& u_measured) {
  if (aug_ && u_measured.size() == m_) xi_.tail(m_) = u_measured;
  e_ = xi_;
  e_.noalias() -= Hd_ * z_;
  c_.noalias() = -K1_ * e_;
  c_.noalias() -= K2_ * z_;
}

ActuatorHold::ActuatorHold(const LoopSpec& spec, const TrackingForm& form)
    : spec_(spec),
      options_(spec.controller),
      n_(spec.design->num_states()),
      m_(form.m()),
      na_(form.na()),
      nd_(form.nd()) {
  if (options_.packet_length < 1)
    throw std::invalid_argument("controller: packet_length: expected an integer >= 1");
  command_.setZero(m_);
  x_buf_.setZero(n_);
  u_buf_.setZero(m_);
  z_buf_.setZero(nd_);
  zd_buf_.setZero(form.nr());
  K1_buf_.setZero(m_, na_);
  K2_buf_.setZero(m_, nd_);
  if (options_.packet_plan == PacketPlan::kStops)
    stops_planner_ = std::make_unique<StopsPlanner>(
        form, spec.Qa, spec.R, spec.simulation.sampling_time, options_.plan_horizon);
  switch (options_.hold) {
    case HoldKind::kZoh:
      message_size_ = m_;
      break;
    case HoldKind::kGenerator:
      message_size_ = n_ + nd_ + m_ * (na_ + nd_);
      generator_ = std::make_unique<DesignReplica>(spec);
      break;
    case HoldKind::kPacket:
      message_size_ = m_ * options_.packet_length;
      packet_.setZero(m_, options_.packet_length);
      predictor_ = std::make_unique<DesignReplica>(spec);
      if (options_.packet_law == PacketLaw::kResolved) {
        planner_form_ = std::make_unique<TrackingForm>(*spec.design, spec.reference,
                                                       spec.sdc_weights, spec.augment_input,
                                                       spec.alpha, WithDisturbanceStates(spec));
        ControllerOptions po = ControllerOptionsOf(spec);
        po.trigger = TriggerMode::kPeriodic;
        po.compute_gamma_star = false;
        po.hold = HoldKind::kZoh;
        planner_ = std::make_unique<SdreHinfController>(*planner_form_, spec.Qa, spec.R, po);
      }
      break;
  }
}

ActuatorHold::~ActuatorHold() = default;

void ActuatorHold::Compose(const SdreHinfController& ctrl, const VecRef& x, const VecRef& u,
                           const VecRef& zd, Eigen::VectorXd& message) {
  const int nr = static_cast<int>(zd.size());
  z_buf_.head(nr) = zd;
  if (nd_ > nr) z_buf_.tail(nd_ - nr) = ctrl.disturbance_estimate();
  // The stops plan (P) when a stop is active in it (stops_plan.h), else the SDRE's commands.
  if (stops_planner_ && options_.hold != HoldKind::kGenerator) {
    u_buf_ = u;
    if (stops_planner_->Plan(ctrl.error(), z_buf_, u_buf_, ctrl.P11(), ctrl.P12())) {
      const int N = options_.hold == HoldKind::kPacket ? options_.packet_length : 1;
      for (int k = 0; k < N; ++k) message.segment(k * m_, m_) = stops_planner_->rates().col(k);
      ++stops_plans_;
      return;
    }
  }
  switch (options_.hold) {
    case HoldKind::kZoh:
      message = ctrl.candidate();
      return;
    case HoldKind::kGenerator: {
      message.head(n_) = x;
      message.segment(n_, nd_) = z_buf_;
      Eigen::Map<Eigen::MatrixXd>(message.data() + n_ + nd_, m_, na_) = ctrl.K1();
      Eigen::Map<Eigen::MatrixXd>(message.data() + n_ + nd_ + m_ * na_, m_, nd_) = ctrl.K2();
      return;
    }
    case HoldKind::kPacket: {
      const int N = options_.packet_length;
      message.head(m_) = ctrl.candidate();
      if (options_.packet_law == PacketLaw::kFrozenGain) {
        predictor_->Load(x, u, z_buf_, ctrl.K1(), ctrl.K2());
        for (int k = 1; k < N; ++k) {
          predictor_->Propagate(predictor_->command(), options_.hold_model);
          predictor_->UpdateCommand(Eigen::VectorXd());
          message.segment(k * m_, m_) = predictor_->command();
        }
        return;
      }
      predictor_->SetState(x, u, z_buf_);
      if (nd_ > nr) planner_->SetDisturbanceEstimate(ctrl.disturbance_estimate());
      for (int k = 1; k < N; ++k) {
        const auto c = message.segment((k - 1) * m_, m_);
        bool admissible = predictor_->Propagate(c, HoldModel::kNonlinear);
        if (admissible) {
          const Eigen::VectorXd& xi = predictor_->xi();
          x_buf_ = xi.head(n_);
          if (spec_.augment_input) u_buf_ = xi.tail(m_);
          zd_buf_ = predictor_->z().head(nr);
          admissible = planner_->Sample(0.0, x_buf_, u_buf_, zd_buf_, c, /*first=*/true).admissible;
        }
        message.segment(k * m_, m_) = admissible ? planner_->candidate() : Eigen::VectorXd(c);
      }
      return;
    }
  }
}

void ActuatorHold::Receive(const Eigen::VectorXd& message, const VecRef& u) {
  switch (options_.hold) {
    case HoldKind::kZoh:
      command_ = message;
      return;
    case HoldKind::kGenerator:
      x_buf_ = message.head(n_);
      z_buf_ = message.segment(n_, nd_);
      K1_buf_ = Eigen::Map<const Eigen::MatrixXd>(message.data() + n_ + nd_, m_, na_);
      K2_buf_ = Eigen::Map<const Eigen::MatrixXd>(message.data() + n_ + nd_ + m_ * na_, m_, nd_);
      generator_->Load(x_buf_, u, z_buf_, K1_buf_, K2_buf_);
      ok_ = true;
      command_ = generator_->command();
      return;
    case HoldKind::kPacket:
      packet_ = Eigen::Map<const Eigen::MatrixXd>(message.data(), m_, options_.packet_length);
      packet_index_ = 0;
      command_ = packet_.col(0);
      return;
  }
}

void ActuatorHold::Advance(const VecRef& u) {
  switch (options_.hold) {
    case HoldKind::kZoh:
      return;
    case HoldKind::kGenerator:
      if (!ok_) return;  // a failed model copy holds its last command
      ok_ = generator_->Propagate(command_, options_.hold_model);
      if (!ok_) return;
      generator_->UpdateCommand(u);
      command_ = generator_->command();
      return;
    case HoldKind::kPacket:
      packet_index_ = std::min(packet_index_ + 1, options_.packet_length - 1);
      command_ = packet_.col(packet_index_);
      return;
  }
}

}  // namespace etsdre

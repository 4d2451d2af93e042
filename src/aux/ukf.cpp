// The unscented Kalman filter (aux/ukf.h, thesis 4.3.3).
#include "msvio/aux/ukf.h"

#include <Eigen/Cholesky>

namespace msvio {

void UnscentedKalmanFilter::reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) {
  x_ = x0;
  P_ = 0.5 * (P0 + P0.transpose());
}

bool UnscentedKalmanFilter::sigmaPoints(const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov,
                                        Eigen::MatrixXd& X, Eigen::VectorXd& wm, Eigen::VectorXd& wc) const {
  const int L = static_cast<int>(mean.size());
  const double a2 = options_.alpha * options_.alpha;
  const double lambda = a2 * (L + options_.kappa) - L;
  Eigen::LLT<Eigen::MatrixXd> llt((L + lambda) * cov);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd S = llt.matrixL();
  X.resize(L, 2 * L + 1);
  X.col(0) = mean;
  for (int i = 0; i < L; ++i) {
    X.col(1 + i) = mean + S.col(i);
    X.col(1 + L + i) = mean - S.col(i);
  }
  wm = Eigen::VectorXd::Constant(2 * L + 1, 1.0 / (2.0 * (L + lambda)));
  wc = wm;
  wm(0) = lambda / (L + lambda);
  wc(0) = wm(0) + 1.0 - a2 + options_.beta;
  return true;
}

Status UnscentedKalmanFilter::predict(const Process& f, const Eigen::MatrixXd& Q) {
  const int n = static_cast<int>(x_.size());
  const int nw = static_cast<int>(Q.rows());
  Eigen::VectorXd xa = Eigen::VectorXd::Zero(n + nw);
  xa.head(n) = x_;
  Eigen::MatrixXd Pa = Eigen::MatrixXd::Zero(n + nw, n + nw);
  Pa.topLeftCorner(n, n) = P_;
  Pa.bottomRightCorner(nw, nw) = Q;
  Eigen::MatrixXd X;
  Eigen::VectorXd wm, wc;
  if (!sigmaPoints(xa, Pa, X, wm, wc)) return Status::Error("UKF prediction: covariance not positive definite");
  Eigen::MatrixXd Y(n, X.cols());
  for (int i = 0; i < X.cols(); ++i) Y.col(i) = f(X.col(i).head(n), X.col(i).tail(nw));
  const Eigen::VectorXd mean = Y * wm;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < Y.cols(); ++i) {
    const Eigen::VectorXd d = Y.col(i) - mean;
    P += wc(i) * d * d.transpose();
  }
  x_ = mean;
  P_ = 0.5 * (P + P.transpose());
  return Status::Ok();
}

bool UnscentedKalmanFilter::update(const Measurement& h, const Eigen::VectorXd& z, const Eigen::MatrixXd& R,
                                   double gate, double* mahalanobis2) {
  Eigen::MatrixXd X;
  Eigen::VectorXd wm, wc;
  if (!sigmaPoints(x_, P_, X, wm, wc)) return false;
  const int m = static_cast<int>(z.size());
  Eigen::MatrixXd Z(m, X.cols());
  for (int i = 0; i < X.cols(); ++i) Z.col(i) = h(X.col(i));
  const Eigen::VectorXd zhat = Z * wm;
  Eigen::MatrixXd S = R;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(x_.size(), m);
  for (int i = 0; i < X.cols(); ++i) {
    const Eigen::VectorXd dz = Z.col(i) - zhat;
    S += wc(i) * dz * dz.transpose();
    C += wc(i) * (X.col(i) - x_) * dz.transpose();
  }
  Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::VectorXd r = z - zhat;
  const double d2 = r.dot(ldlt.solve(r));
  if (mahalanobis2) *mahalanobis2 = d2;
  if (gate > 0.0 && !(d2 <= gate)) return false;
  const Eigen::MatrixXd K = ldlt.solve(C.transpose()).transpose();
  x_ += K * r;
  const Eigen::MatrixXd P = P_ - K * S * K.transpose();
  P_ = 0.5 * (P + P.transpose());
  return true;
}

}  // namespace msvio

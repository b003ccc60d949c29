#pragma once
/// @file types.hpp
/// The one place where the library's Eigen types are named. Sizes known at compile time (the
/// seed's 6 states, 4 measurements, 2 inputs, or one axis' 3/2/1) give fixed-size types; the
/// generic LTI path uses `Dynamic`. Role names say what a matrix is for, not only its shape.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "cmkf/constants.hpp"

namespace cmkf {

inline constexpr int Dynamic = Eigen::Dynamic;

template <int N>
using Vector = Eigen::Matrix<double, N, 1>;
template <int R, int C>
using Matrix = Eigen::Matrix<double, R, C>;
/// Symmetric positive semidefinite N x N matrix (state or noise covariance).
template <int N>
using Covariance = Eigen::Matrix<double, N, N>;
/// State-transition matrix F (N x N).
template <int N>
using Transition = Eigen::Matrix<double, N, N>;
/// Input matrix B (N x U).
template <int N, int U>
using InputMatrix = Eigen::Matrix<double, N, U>;
/// Measurement matrix H (M x N).
template <int M, int N>
using MeasurementMatrix = Eigen::Matrix<double, M, N>;
/// Kalman gain K (N x M).
template <int N, int M>
using Gain = Eigen::Matrix<double, N, M>;

using VectorX = Eigen::VectorXd;
using MatrixX = Eigen::MatrixXd;

/// The measurement components present at one epoch of a partial measurement (indices into z,
/// increasing, none repeated): H's rows and R's block that the update uses (docs/math.md,
/// "Partial measurements").
using MeasurementRows = std::vector<int>;

/// Compile-time size product that stays Dynamic when either factor is.
constexpr int size_product(int a, int b) {
  return (a == Dynamic || b == Dynamic) ? Dynamic : a * b;
}

}  // namespace cmkf

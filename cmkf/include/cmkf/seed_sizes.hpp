#pragma once
/// @file seed_sizes.hpp
/// The sizes of the seed's two-axis model (seed_model.hpp), on their own so that a header can
/// name them without the model: state [r_x v_x b_x r_y v_y b_y], input [dv_x dv_y], fixes
/// [r_x v_x r_y v_y]; one axis has the states [r v b], the fixes [r v] and one input.
namespace cmkf::seed {

inline constexpr int kStates = 6;
inline constexpr int kMeasurements = 4;
inline constexpr int kInputs = 2;
inline constexpr int kAxisStates = 3;
inline constexpr int kAxisMeasurements = 2;
inline constexpr int kAxisInputs = 1;

}  // namespace cmkf::seed

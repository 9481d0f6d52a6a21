// The scalar measurement update of the UWB filters (uwb_ekf.hpp). Every range goes through the
// generic hardened scalar Kalman update of kalman_update.hpp (joseph_update, rank1_update, the gate
// gate_and_weight, the diagnostics ScalarUpdateDiag with its UpdateStatus); nothing of it is
// UWB-specific, so this header only includes that one. In the diagnostics of a range the innovation
// is in m and its variance in m^2.
#pragma once

#include "bracelet/kernels/kalman_update.hpp"

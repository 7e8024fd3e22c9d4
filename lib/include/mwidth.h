/* SPDX-License-Identifier: BSD-3-Clause */
/* mwidth.h: libmwidth, direct virtual-mass rendering after Colonnese & Okamura,
 * "M-Width: Stability, Noise Characterization, and Accuracy of Rendering
 * Virtual Mass". One include for the whole public API; a header per concept.
 * SI units throughout: kg, N*s/m, N/m, N, m, s, rad/s (Hz where named f). */
#ifndef MWIDTH_H
#define MWIDTH_H

#include "mwidth/version.h"
#include "mwidth/errors.h"
#include "mwidth/quantize.h"
#include "mwidth/diff.h"
#include "mwidth/lowpass.h"
#include "mwidth/filter.h"
#include "mwidth/law.h"
#include "mwidth/law_n.h"
#include "mwidth/norm.h"
#include "mwidth/device.h"
#include "mwidth/stability.h"
#include "mwidth/passivity.h"
#include "mwidth/noise.h"
#include "mwidth/accuracy.h"
#include "mwidth/plant.h"
#include "mwidth/simulate.h"
#include "mwidth/identify.h"
#include "mwidth/sweep.h"
#include "mwidth/monitor.h"
#include "mwidth/gate.h"
#include "mwidth/renderer.h"
#include "mwidth/mdof.h"
#include "mwidth/mdof_sim.h"

#endif

#pragma once
/// @file ImuToBody moved to the odometry manager's module: msvio/odom/body_output.h. This header
/// stays so that code written against the pipeline's include path still compiles.
#include "msvio/odom/body_output.h"

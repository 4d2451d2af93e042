#pragma once
/// @file Image packets passed from the dataset readers (or a live driver) to the front-end.
/// Time stamps are int64 nanoseconds on the sensor's clock; the camera's time offset
/// (CameraCalibration::time_offset_ns) is applied by the consumer, not here.

#include <opencv2/core/mat.hpp>

#include "msvio/core/time.h"

namespace msvio {

/// One camera image, 8-bit grey (CV_8UC1) unless the reader was asked for the raw pixels.
struct ImageFrame {
  Timestamp t_ns = 0;  ///< exposure time stamp [ns]
  int cam_id = 0;      ///< index of the camera in the rig / the reader's cameras()
  cv::Mat image;
};

/// One depth image registered to camera `cam_id`: depth along the optical axis in metres
/// (CV_32FC1); 0 marks pixels without a measurement.
struct DepthFrame {
  Timestamp t_ns = 0;  ///< [ns]
  int cam_id = 0;      ///< index of the camera the depth image is registered to
  int depth_id = 0;    ///< index of the depth stream in the reader's depthCameras()
  cv::Mat depth;       ///< [m], CV_32FC1
};

}  // namespace msvio

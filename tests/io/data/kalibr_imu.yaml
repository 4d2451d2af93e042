# A Kalibr IMU configuration (imu.yaml, the input of kalibr_calibrate_imu_camera), written for
# msvio's tests: continuous-time noise densities of a consumer-grade IMU.
#Accelerometers
accelerometer_noise_density: 1.86e-03   #Noise density (continuous-time)
accelerometer_random_walk:   4.33e-04   #Bias random walk
#Gyroscopes
gyroscope_noise_density:     1.87e-04   #Noise density (continuous-time)
gyroscope_random_walk:       2.66e-05   #Bias random walk
rostopic:                    /imu0      #the IMU ROS topic
update_rate:                 400.0      #Hz (for discretization of the values above)

# Imperfect sensors, one at a time, then all together. Force values per axis in
# the motion-plane frame; the delay in physics steps (1 ms at the default 1 kHz).
description: force-sensor noise, bias, low-pass, delay, quantisation; encoder noise
scenarios:
  sensor_noise:
    sensor: {force_noise: 0.5}
  sensor_bias:
    sensor: {force_bias_x: 1.0, force_bias_z: 1.0}
  sensor_lowpass:
    sensor: {force_cutoff: 50.0}
  sensor_delay:
    sensor: {force_delay: 2}
  sensor_quantisation:
    sensor: {force_resolution: 0.1}
  encoder_noise:
    sensor: {encoder_noise: 1.0e-4}
  sensor_all:
    include: [sensor_noise, sensor_bias, sensor_lowpass, sensor_delay, sensor_quantisation, encoder_noise]

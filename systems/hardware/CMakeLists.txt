# systems/hardware: the hardware backend -- MAVLink v2 codec, UDP transport, the FCU blocks (issue 8).
# CRC, signing (SHA-256 from OpenSSL's libcrypto, private) and the messages we speak.
spinner_library(NAME spinner_systems_hardware
  SOURCES mavlink_crc.cc mavlink_messages.cc mavlink_frame.cc udp_transport.cc mavlink_link.cc fcu_blocks.cc
          livox_packets.cc livox_sources.cc livox_packet_writer.cc serial_transport.cc link_watchdog.cc
          fcu_emulator_blocks.cc fcu_odometry_sink.cc
  DEPS spinner_systems_framework spinner_vehicle
  PRIVATE_DEPS OpenSSL::Crypto)

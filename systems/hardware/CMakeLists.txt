# systems/hardware: the hardware backend's wire codecs (issue 8) -- MAVLink 2 framing,
# CRC, signing (SHA-256 from OpenSSL's libcrypto, private) and the messages we speak.
spinner_library(NAME spinner_systems_hardware
  SOURCES mavlink_crc.cc mavlink_messages.cc mavlink_frame.cc
  PRIVATE_DEPS OpenSSL::Crypto)

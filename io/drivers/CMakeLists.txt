# Scanner drivers: Velodyne packets and pcap captures.
roomex_library(roomex_io_drivers
  SOURCES velodyne.cc pcap.cc
  PUBLIC_DEPS roomex_io_net roomex_io_formats)

# Everything that crosses the process boundary, one library a job. The sub-folders use
# io/formats and not each other, except io/drivers, whose UDP receiver is io/net's socket.
add_subdirectory(formats)
add_subdirectory(config)
add_subdirectory(report)
add_subdirectory(net)
add_subdirectory(drivers)

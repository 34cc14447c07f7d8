// Synthetic Velodyne data for the tests: the packets of a sensor spinning in a box room.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "io/drivers/pcap.h"
#include "io/drivers/velodyne.h"

namespace roomex::io::synthetic_velodyne {

inline constexpr double kDeg = M_PI / 180.0;
inline constexpr uint32_t kSensorIp = 0xC0A801C9;  // 192.168.1.201, a Velodyne's default
inline constexpr uint32_t kHostIp = 0xC0A80164;    // 192.168.1.100

// A box room around the sensor: x in [-4, 4], y in [-3, 3], floor z = -1, ceiling 1.5,
// with an open window (no return) for block azimuths in [40, 50) deg.
inline double RangeToBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d lo(-4, -3, -1), hi(4, 3, 1.5);
  double t = 1e9;
  for (int i = 0; i < 3; ++i) {
    if (d[i] > 1e-12) t = std::min(t, (hi[i] - o[i]) / d[i]);
    if (d[i] < -1e-12) t = std::min(t, (lo[i] - o[i]) / d[i]);
  }
  return t;
}
inline bool InWindow(int block_centideg) { return block_centideg >= 4000 && block_centideg < 5000; }

// Packets of a sensor spinning at a constant rate in the box room: block azimuths start
// at `start_centideg` and advance `step_centideg` per block (VLP-16 at 10 Hz: 40, i.e.
// 0.2 deg per firing sequence; HDL-32E: 16). The ranges are cast along the very beams
// the manuals define, so every decoded point lies on the box.
inline std::vector<std::string> RoomPackets(VelodyneModel model, int start_centideg,
                                            int step_centideg, int packets) {
  const bool vlp16 = model == VelodyneModel::kVlp16;
  std::vector<std::string> out;
  for (int p = 0; p < packets; ++p) {
    VelodynePacketSpec spec;
    spec.model = model;
    spec.timestamp_us = static_cast<uint32_t>(p * (vlp16 ? 1327 : 553));
    for (int b = 0; b < 12; ++b) {
      const int az = (start_centideg + (p * 12 + b) * step_centideg) % 36000;
      spec.azimuth_centideg[b] = static_cast<uint16_t>(az);
      for (int ch = 0; ch < 32; ++ch) {
        const int laser = vlp16 ? ch % 16 : ch;
        const double fraction =
            vlp16 ? (laser * 2.304 + (ch / 16) * 55.296) / 110.592 : laser * 1.152 / 46.08;
        const double a = (az + step_centideg * fraction) / 100.0 * kDeg;
        const double w = (vlp16 ? Vlp16ElevationDeg()[laser] : Hdl32eElevationDeg()[laser]) * kDeg;
        const Eigen::Vector3d o(0, 0, vlp16 ? Vlp16VerticalOffsetMm()[laser] * 1e-3 : 0.0);
        const Eigen::Vector3d d(std::cos(w) * std::sin(a), std::cos(w) * std::cos(a), std::sin(w));
        spec.distance_2mm[b][ch] =
            InWindow(az) ? 0 : static_cast<uint16_t>(std::lround(RangeToBox(o, d) / 0.002));
        spec.reflectivity[b][ch] = static_cast<uint8_t>(ch * 7);
      }
    }
    out.push_back(EncodeVelodynePacket(spec));
  }
  return out;
}

// The Ethernet frame a capture of the sensor holds for `payload` sent to `port`.
inline std::string Udp(uint16_t port, const std::string& payload) {
  return BuildEthernetUdpPacket(kSensorIp, kHostIp, port, port, payload);
}

}  // namespace roomex::io::synthetic_velodyne

// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The RSI device on two CiA 401 nodes with the default mapping, as the decoder's tests and
// fuzz_canopen use it: node 1 pots ch18..25 on analog inputs 1..8, node 2 the ninth pot on
// analog input 1 and the five switches on digital inputs 1..5; 16-bit values as 12-bit counts.
#include "parakin/drivers/canopen_codec.hpp"

namespace parakin::drivers::canopen::fixtures {

inline DecoderConfig rsi_two_nodes(bool sync, std::int64_t heartbeat1_ns, std::int64_t heartbeat2_ns) {
  DecoderConfig c;
  c.sync = sync;
  c.nodes = {{1, heartbeat1_ns}, {2, heartbeat2_ns}};
  const TpdoMaps m1 = cia401_default_mapping(1, 8, 0), m2 = cia401_default_mapping(2, 1, 1);
  for (const ChannelSpec& s : cia401_channels({18, 19, 20, 21, 22, 23, 24, 25}, {}, 1.0 / 16, 2048, 4095))
    c.channels.push_back(resolve_channel(1, s, m1));
  for (const ChannelSpec& s : cia401_channels({26}, {27, 28, 29, 30, 31}, 1.0 / 16, 2048, 4095))
    c.channels.push_back(resolve_channel(2, s, m2));
  return c;
}

}  // namespace parakin::drivers::canopen::fixtures

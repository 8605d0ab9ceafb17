#include <vector>

#include <gtest/gtest.h>

#include "ems/camera_frame_t.hpp"
#include "ems/robot_state_t.hpp"
#include "lcmtypes/buses.h"
#include "tests/lcmtypes/sample_messages.h"

namespace ems {
namespace {

template <typename Message>
Message RoundTrip(const Message& message) {
  std::vector<uint8_t> buffer(message.getEncodedSize());
  EXPECT_EQ(message.encode(buffer.data(), 0, static_cast<int>(buffer.size())), static_cast<int>(buffer.size()));
  Message decoded;
  EXPECT_EQ(decoded.decode(buffer.data(), 0, static_cast<int>(buffer.size())), static_cast<int>(buffer.size()));
  return decoded;
}

TEST(LcmTypes, RobotStateRoundTrips) {
  robot_state_t state = testing::SampleRobotState({0.1, 0.2, 0.9}, 0.5);
  state.utime = 150000;
  state.episode_id = 3;
  state.tick = 3;
  const robot_state_t decoded = RoundTrip(state);
  EXPECT_EQ(decoded.ee_position_m, state.ee_position_m);
  EXPECT_EQ(decoded.joint_position_rad, state.joint_position_rad);
  EXPECT_EQ(decoded.tick, 3);
}

TEST(LcmTypes, CameraFrameCarriesImagesInTheCommonLayout) {
  camera_frame_t frame{};
  frame.num_views = 1;
  frame.view_names = {"agentview"};
  image_t image{};
  image.width = 2;
  image.height = 1;
  image.row_stride = 6;
  image.pixelformat = image_t::PIXEL_FORMAT_RGB;
  image.data = {1, 2, 3, 4, 5, 6};
  image.size = 6;
  image.nmetadata = 0;
  frame.images = {image};
  const camera_frame_t decoded = RoundTrip(frame);
  ASSERT_EQ(decoded.images.size(), 1u);
  EXPECT_EQ(decoded.images[0].data, image.data);
  EXPECT_EQ(image_t::PIXEL_FORMAT_RGB, 859981650);
  EXPECT_EQ(image_t::PIXEL_FORMAT_MJPEG, 1196444237);
}

// Issue 19: the bus plan every process is given (--lcm-buses) and the URLs it names.
TEST(Buses, PlanRoundTripsAndUrlsKeepTheGroupAndOptions) {
  EXPECT_EQ(buses::WithPort("udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608", 40001),
            "udpm://239.255.76.67:40001?ttl=0&recv_buf_size=8388608");
  EXPECT_EQ(buses::WithPort("udpm://239.255.76.67:7667", 5), "udpm://239.255.76.67:5");
  EXPECT_THROW(buses::WithPort("udpm://239.255.76.67?ttl=0", 5), std::invalid_argument);
  EXPECT_THROW(buses::WithPort("memq://", 5), std::invalid_argument);
  EXPECT_EQ(buses::PortOf("udpm://239.255.76.67:7667?ttl=0"), 7667);
  const std::map<std::string, int> plan = buses::Parse("CAMERAS=7700,,SIM_STATE=7701");
  EXPECT_EQ(plan, (std::map<std::string, int>{{"CAMERAS", 7700}, {"SIM_STATE", 7701}}));
  EXPECT_EQ(buses::Format(plan), "CAMERAS=7700,SIM_STATE=7701");
  EXPECT_TRUE(buses::Parse("").empty());
  for (const char* bad :
       {"CAMERAS", "CAMERAS=", "=7700", "CAMERAS=77x", "CAMERAS=0", "CAMERAS=65536", "CAMERAS=-3", "CAMERAS=999999"}) {
    EXPECT_THROW(buses::Parse(bad), std::invalid_argument) << bad;
  }
}

}  // namespace
}  // namespace ems

// The websocket policy kind and its protocol codec against an independent peer: the
// Python server tests/remote/openpi_peer_server.py (python3-websockets, python3-msgpack),
// started on a free loopback port by each test. Only loopback TCP, no LCM.
#include <chrono>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "learning/policy.h"
#include "learning/remote/openpi_protocol.h"
#include "learning/remote/websocket_connection.h"
#include "learning/remote/websocket_policy.h"
#include "procs/runtime/launcher/listening_child.h"
#include "sim/task.h"
#include "sim/world.h"

namespace ems::learning {
namespace {

constexpr int kPeerChunk = 6;

std::unique_ptr<launcher::ListeningChild> StartPeer(int port = 0) {
  return std::make_unique<launcher::ListeningChild>(
      std::vector<std::string>{"/usr/bin/python3", EMS_SOURCE_DIR "/tests/remote/openpi_peer_server.py", "--port",
                               std::to_string(port), "--chunk", std::to_string(kPeerChunk)},
      20.0);
}

// The peer's actions: (k % 17) / 16 - 0.5 for entry k, exact in float32.
std::vector<float> PeerActions(int rows) {
  std::vector<float> values;
  for (int k = 0; k < rows * 7; ++k) values.push_back(static_cast<float>((k % 17) / 16.0 - 0.5));
  return values;
}

CameraImage View(const std::string& name, int size, int salt) {
  CameraImage image{name, size, size, std::vector<uint8_t>(static_cast<size_t>(size) * size * 3)};
  for (size_t i = 0; i < image.rgb.size(); ++i) image.rgb[i] = static_cast<uint8_t>((i * 31 + salt) % 251);
  return image;
}

Observation MakeObservation() {
  Observation observation;
  observation.episode_id = 42;
  observation.tick = 17;
  observation.images = {View("agentview", 128, 1), View("eye_in_hand", 128, 2)};
  observation.robot.ee_position_m = {0.123456789012345, -0.2, 0.9876543210987};
  observation.robot.ee_axis_angle_rad = {3.1, -0.05, 1e-17};
  observation.robot.finger_left_m = 0.0391;
  observation.robot.finger_right_m = 0.0389;
  observation.sim_qpos = {0.1, 0.2, 1.0 / 3.0};
  observation.sim_qvel = {-1e-9, 2.5};
  return observation;
}

EpisodeInfo Episode(const std::string& prompt) { return {42, "spatial", "red_cube_on_plate", prompt, 100001, 220}; }

WebsocketPolicyConfig Settings(int port) {
  WebsocketPolicyConfig settings;
  settings.url = "ws://127.0.0.1:" + std::to_string(port);
  settings.image_size = 0;
  settings.resize = "none";
  settings.request_timeout_s = 5.0;
  settings.reconnect_initial_s = 0.05;
  settings.reconnect_max_s = 0.2;
  return settings;
}

std::unique_ptr<Policy> MakeRemote(const WebsocketPolicyConfig& settings, int executable = 5, int redundant = 1) {
  PolicyConfig config;
  config.kind = "websocket";
  config.executable_actions = executable;
  config.redundant_actions = redundant;
  config.websocket = settings;
  return MakePolicy(config);
}

const RemoteCallStats& Stats(const std::unique_ptr<Policy>& policy) {
  return dynamic_cast<const WebsocketPolicy&>(*policy).stats();
}

// The failure an Infer throws, and its message.
std::pair<RemoteFailure, std::string> FailureOf(Policy& policy, const Observation& observation) {
  try {
    policy.Infer(observation);
  } catch (const RemoteError& error) {
    return {error.failure(), error.what()};
  }
  ADD_FAILURE() << "Infer did not fail";
  return {RemoteFailure::kConnect, ""};
}

TEST(OpenpiProtocol, ArraysTravelExactlyBothWaysThroughAnIndependentPeer) {
  const auto peer = StartPeer();
  WebsocketPolicyConfig settings = Settings(peer->port());
  settings.rig_extras = true;
  WebsocketConnection connection(ParseWebsocketUrl(settings.url), 10.0);
  const nlohmann::json metadata = DecodeMetadata(connection.metadata());
  EXPECT_EQ(metadata.at("server"), "openpi_peer");
  EXPECT_EQ(metadata.at("chunk"), kPeerChunk);

  const Observation sent = MakeObservation();
  const std::string first = connection.Call(EncodeObservationRequest(settings, sent, Episode("pick it up")), 10.0);
  // Server -> client: the actions, exactly.
  const PolicyReply reply = DecodePolicyReply(first);
  EXPECT_EQ(reply.rows, kPeerChunk);
  EXPECT_EQ(reply.columns, 7);
  EXPECT_EQ(reply.actions, PeerActions(kPeerChunk));
  EXPECT_EQ(reply.infer_ms, 1.5);
  EXPECT_EQ(reply.prev_total_ms, -1);  // openpi sends it from the second call on
  // Client -> server -> client: every array the peer unpacked and packed again.
  const DecodedRequest echoed = DecodeObservationRequest(settings, first);
  ASSERT_EQ(echoed.observation.images.size(), 2u);
  for (size_t v = 0; v < 2; ++v) {
    EXPECT_EQ(echoed.observation.images[v].name, sent.images[v].name);
    EXPECT_EQ(echoed.observation.images[v].width, 128);
    EXPECT_EQ(echoed.observation.images[v].rgb, sent.images[v].rgb);
  }
  EXPECT_EQ(echoed.observation.robot.ee_position_m, sent.robot.ee_position_m);
  EXPECT_EQ(echoed.observation.robot.ee_axis_angle_rad, sent.robot.ee_axis_angle_rad);
  EXPECT_EQ(echoed.observation.robot.finger_left_m, sent.robot.finger_left_m);
  EXPECT_EQ(echoed.observation.robot.finger_right_m, sent.robot.finger_right_m);
  EXPECT_EQ(echoed.observation.sim_qpos, sent.sim_qpos);
  EXPECT_EQ(echoed.observation.sim_qvel, sent.sim_qvel);
  EXPECT_EQ(echoed.observation.tick, 17);
  EXPECT_TRUE(echoed.has_episode_id);
  EXPECT_EQ(echoed.episode.episode_id, 42);
  EXPECT_EQ(echoed.episode.instruction, "pick it up");
  EXPECT_EQ(echoed.episode.task_name, "red_cube_on_plate");
  EXPECT_EQ(echoed.episode.seed, 100001u);

  // openpi's LIBERO layout: 224 px padded views, state (eef pos, axis-angle, gripper qpos).
  WebsocketPolicyConfig libero = Settings(peer->port());
  libero.image_size = 224;
  libero.resize = "pad";
  const std::string second = connection.Call(EncodeObservationRequest(libero, sent, Episode("pick it up")), 10.0);
  EXPECT_GE(DecodePolicyReply(second).prev_total_ms, 0.0);
  const DecodedRequest padded = DecodeObservationRequest(libero, second);
  ASSERT_EQ(padded.observation.images.size(), 2u);
  EXPECT_EQ(padded.observation.images[0].width, 224);
  EXPECT_EQ(padded.observation.images[0].height, 224);
  const NdArray expected = PrepareImage(libero, sent.images[0]);
  EXPECT_EQ(std::string(padded.observation.images[0].rgb.begin(), padded.observation.images[0].rgb.end()),
            expected.data);
  const std::vector<double> state = EncodeState(libero.state_layout, sent.robot);
  ASSERT_EQ(state.size(), 8u);
  EXPECT_EQ(state[6], 0.0391);
  EXPECT_EQ(state[7], -0.0389);  // robosuite's right finger joint is negative when open
  EXPECT_EQ(padded.observation.robot.finger_right_m, 0.0389);
}

TEST(WebsocketPolicy, ReturnsTheExecutableAndRedundantRowsOfTheServersActions) {
  const auto peer = StartPeer();
  const auto policy = MakeRemote(Settings(peer->port()), 4, 1);
  EXPECT_EQ(policy->description(), "websocket ws://127.0.0.1:" + std::to_string(peer->port()) + ", chunk 4+1");
  EXPECT_TRUE(policy->needs_images());
  policy->StartEpisode(Episode("put the red cube on the plate"));
  const ActionChunk chunk = policy->Infer(MakeObservation());
  EXPECT_EQ(chunk.action_dim, 7);
  EXPECT_EQ(chunk.num_executable, 4);
  std::vector<float> expected = PeerActions(5);
  EXPECT_EQ(chunk.values, expected);
  EXPECT_EQ(ValidateChunk(chunk, 7), "");
  EXPECT_EQ(Stats(policy).answered, 1);
  EXPECT_EQ(Stats(policy).last_server_infer_ms, 1.5);
  EXPECT_NE(dynamic_cast<const WebsocketPolicy&>(*policy).server_metadata().find("openpi_peer"), std::string::npos);
}

TEST(WebsocketPolicy, ServerErrorFrameIsACountedErrorAndTheNextCallReconnects) {
  const auto peer = StartPeer();
  const auto policy = MakeRemote(Settings(peer->port()));
  policy->StartEpisode(Episode("error"));
  const auto [failure, message] = FailureOf(*policy, MakeObservation());
  EXPECT_EQ(failure, RemoteFailure::kServerError);
  EXPECT_NE(message.find("the server reported an error"), std::string::npos) << message;
  EXPECT_NE(message.find("RuntimeError: the test server was asked to fail"), std::string::npos) << message;
  policy->StartEpisode(Episode("fine"));
  EXPECT_EQ(policy->Infer(MakeObservation()).values, PeerActions(6));
  EXPECT_EQ(Stats(policy).failures.at("server_error"), 1);
  EXPECT_EQ(Stats(policy).connects, 2);
  EXPECT_EQ(policy->status_detail(), "remote_calls=2 answered=1 connects=2 server_error=1");
}

TEST(WebsocketPolicy, TimeoutIsACountedErrorAndTheNextCallReconnects) {
  const auto peer = StartPeer();
  WebsocketPolicyConfig settings = Settings(peer->port());
  settings.request_timeout_s = 0.3;
  const auto policy = MakeRemote(settings);
  policy->StartEpisode(Episode("sleep:5"));
  const auto [failure, message] = FailureOf(*policy, MakeObservation());
  EXPECT_EQ(failure, RemoteFailure::kTimeout);
  EXPECT_NE(message.find("no answer within"), std::string::npos) << message;
  policy->StartEpisode(Episode("fine"));
  EXPECT_EQ(policy->Infer(MakeObservation()).values, PeerActions(6));
  EXPECT_EQ(Stats(policy).failures.at("timeout"), 1);
}

TEST(WebsocketPolicy, MalformedRepliesAreCountedWithWhatIsWrong) {
  const auto peer = StartPeer();
  const auto policy = MakeRemote(Settings(peer->port()));
  const std::pair<std::string, std::string> cases[] = {
      {"garbage", "is not valid msgpack"},
      {"bad_shape", "'actions' has shape [6, 3], expected at least 6 rows (executable + redundant) of 7"},
      {"nan", "'actions' has a non-finite value at row 1, column 2"},
      {"close", "the server closed the connection (code 1000)"},
  };
  for (const auto& [prompt, expected] : cases) {
    policy->StartEpisode(Episode(prompt));
    const auto [failure, message] = FailureOf(*policy, MakeObservation());
    EXPECT_EQ(failure, prompt == "close" ? RemoteFailure::kClosed : RemoteFailure::kMalformed) << prompt;
    EXPECT_NE(message.find(expected), std::string::npos) << prompt << ": " << message;
  }
  // More executable + redundant rows than the server predicts.
  const auto greedy = MakeRemote(Settings(peer->port()), 6, 1);
  greedy->StartEpisode(Episode("fine"));
  EXPECT_NE(FailureOf(*greedy, MakeObservation()).second.find("expected at least 7 rows"), std::string::npos);
  policy->StartEpisode(Episode("fine"));
  EXPECT_EQ(policy->Infer(MakeObservation()).values, PeerActions(6));
  EXPECT_EQ(Stats(policy).failures.at("malformed"), 3);
  EXPECT_EQ(Stats(policy).failures.at("closed"), 1);
}

TEST(WebsocketPolicy, ReconnectsAfterTheServerRestarts) {
  auto peer = StartPeer();
  const int port = peer->port();
  const auto policy = MakeRemote(Settings(port));
  policy->StartEpisode(Episode("fine"));
  EXPECT_EQ(policy->Infer(MakeObservation()).values, PeerActions(6));
  peer->Stop();
  const RemoteFailure dropped = FailureOf(*policy, MakeObservation()).first;
  EXPECT_TRUE(dropped == RemoteFailure::kClosed || dropped == RemoteFailure::kConnect) << RemoteFailureName(dropped);
  peer = StartPeer(port);
  // The back-off (0.05 s doubling to 0.2 s) refuses calls for a while; then one connects.
  bool answered = false;
  for (int attempt = 0; attempt < 100 && !answered; ++attempt) {
    try {
      EXPECT_EQ(policy->Infer(MakeObservation()).values, PeerActions(6));
      answered = true;
    } catch (const RemoteError&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  EXPECT_TRUE(answered) << policy->status_detail();
  EXPECT_EQ(Stats(policy).connects, 2);
}

TEST(WebsocketPolicy, DeadServerFailsFastDuringTheBackOff) {
  int port = 0;
  {
    const auto peer = StartPeer();  // a port that was free a moment ago, now closed
    port = peer->port();
  }
  WebsocketPolicyConfig settings = Settings(port);
  settings.reconnect_initial_s = 30;
  settings.reconnect_max_s = 60;
  const auto policy = MakeRemote(settings);
  policy->StartEpisode(Episode("fine"));
  EXPECT_EQ(FailureOf(*policy, MakeObservation()).first, RemoteFailure::kConnect);
  const auto [failure, message] = FailureOf(*policy, MakeObservation());
  EXPECT_EQ(failure, RemoteFailure::kConnect);
  EXPECT_NE(message.find("(back-off)"), std::string::npos) << message;
  EXPECT_EQ(Stats(policy).failures.at("connect"), 2);
  EXPECT_EQ(Stats(policy).connects, 0);
}

// ems serve expert with the rig's extras: the expert re-built from the privileged state
// sent over the wire gives exactly the in-process expert's chunks, tick after tick.
TEST(EmsServe, ServedExpertGivesTheInProcessExpertsChunks) {
  launcher::ListeningChild server({EMS_BIN_DIR "/ems_serve", "expert", "--port", "0"}, 30.0);
  WebsocketPolicyConfig settings = Settings(server.port());
  settings.rig_extras = true;
  const auto remote = MakeRemote(settings);
  EXPECT_TRUE(remote->needs_sim_state());
  PolicyConfig local_config;
  local_config.kind = "expert";
  local_config.executable_actions = 5;
  local_config.redundant_actions = 1;
  const auto local = MakePolicy(local_config);
  sim::World world(sim::FindTask("red_cube_on_plate"));
  world.Reset(100003);
  const EpisodeInfo episode{7, "spatial", "red_cube_on_plate", world.task().instruction, 100003, 220};
  local->StartEpisode(episode);
  remote->StartEpisode(episode);
  Observation observation = MakeObservation();
  observation.episode_id = 7;
  observation.sim_qpos.assign(world.data().qpos, world.data().qpos + world.model().nq);
  observation.sim_qvel.assign(world.data().qvel, world.data().qvel + world.model().nv);
  for (int tick = 0; tick < 4; ++tick) {
    observation.tick = tick;
    const ActionChunk expected = local->Infer(observation);
    const ActionChunk served = remote->Infer(observation);
    EXPECT_EQ(served.values, expected.values) << "tick " << tick;
    EXPECT_EQ(served.num_executable, expected.num_executable);
  }
}

TEST(WebsocketPolicy, BadSettingsAreErrorsNamingTheKey) {
  WebsocketPolicyConfig settings = Settings(8000);
  settings.image_size = 5;
  settings.resize = "pad";
  EXPECT_THROW(
      {
        try {
          MakeRemote(settings);
        } catch (const std::invalid_argument& error) {
          EXPECT_STREQ(error.what(), "websocket.image_size: must be 16..1024 px, got 5");
          throw;
        }
      },
      std::invalid_argument);
  const std::pair<nlohmann::json, std::string> cases[] = {
      {{{"url", "http://127.0.0.1:8000"}},
       "websocket.url: expected ws://HOST:PORT[/PATH], got 'http://127.0.0.1:8000'"},
      {{{"bogus", 1}}, "websocket: unknown key 'bogus'"},
      {{{"image_size", "big"}}, "websocket: image_size: expected an integer, got \"big\""},
      {{{"state_layout", {"ee_pos", "elbow"}}}, "websocket.state_layout: unknown part 'elbow'"},
      {{{"request_timeout_s", 0}}, "websocket.request_timeout_s: must be a finite number of seconds > 0"},
      {{{"resize", "none"}}, "websocket.image_size: must be 0 (the rendered size) with resize: none"},
  };
  for (const auto& [json, expected] : cases) {
    try {
      ValidateWebsocketConfig(WebsocketConfigFromJson(json));
      ADD_FAILURE() << json.dump() << " was accepted";
    } catch (const std::invalid_argument& error) {
      EXPECT_EQ(std::string(error.what()).rfind(expected, 0), 0u) << error.what();
    }
  }
  // JSON round trip of every field (the launcher hands ems_policy this JSON).
  settings.image_size = 96;
  settings.rig_extras = true;
  EXPECT_EQ(WebsocketConfigToJson(WebsocketConfigFromJson(WebsocketConfigToJson(settings))),
            WebsocketConfigToJson(settings));
}

}  // namespace
}  // namespace ems::learning

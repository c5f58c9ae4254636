// FdNotifier: a readable descriptor wakes the executor's message event, which drains it; no
// datagram is left unread and the handler runs well before the next periodic event would.
#include "spinner/diagrams/realtime/fd_notifier.h"

#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/systems/framework/leaf_system.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems {
namespace {

// A slow periodic event only: without the notifier nothing would read the socket for 1 s.
class Slow final : public LeafSystem {
 public:
  Slow() {
    DeclarePeriodicPublishEvent(1.0, 0.5, [](const Context&) {});
  }
};

TEST(FdNotifierTest, AReadableSocketRunsTheMessageHandlerWhichDrainsIt) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK, 0, fds), 0);
  DiagramBuilder builder;
  builder.AddSystem<Slow>();
  auto diagram = builder.Build();
  RealtimeExecutorOptions o;
  o.duration = 0.4;
  o.try_realtime_priority = o.lock_memory = false;
  RealtimeExecutor ex(*diagram, o);
  std::atomic<int> received{0}, runs{0};
  FdNotifier* notifier_ptr = nullptr;
  const int id = ex.AddMessageHandler([&](Context&) {
    char buffer[64];
    while (read(fds[0], buffer, sizeof(buffer)) > 0) ++received;
    ++runs;
    notifier_ptr->Acknowledge();
  });
  FdNotifier notifier(fds[0], &ex, id);
  notifier_ptr = &notifier;
  std::thread sender([&] {
    for (int i = 0; i < 20; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      const char byte = static_cast<char>(i);
      ASSERT_EQ(write(fds[1], &byte, 1), 1);
    }
  });
  ex.Run();
  sender.join();
  EXPECT_EQ(received.load(), 20);  // every datagram read by the handler, none left
  EXPECT_GE(runs.load(), 10);      // woken per datagram (some may coalesce), not by a period
  EXPECT_GE(notifier.notifications(), static_cast<std::uint64_t>(runs.load()));
  EXPECT_GT(ex.Stats().message_events, 0);
  close(fds[0]);
  close(fds[1]);
}

TEST(FdNotifierTest, RejectsABadDescriptorOrNoExecutor) {
  DiagramBuilder builder;
  builder.AddSystem<Slow>();
  auto diagram = builder.Build();
  RealtimeExecutor ex(*diagram, RealtimeExecutorOptions{});
  EXPECT_MESSAGE(FdNotifier(-1, &ex, 0), "file descriptor");
  EXPECT_MESSAGE(FdNotifier(0, nullptr, 0), "executor");
}

}  // namespace
}  // namespace spinner::systems

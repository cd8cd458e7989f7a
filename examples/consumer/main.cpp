// Built against an installed hacfrl (find_package). Runs a ring of actors in virtual time
// and checks the token went round.
#include <hac/runtime/actor_system.hpp>

#include <cstdio>
#include <vector>

struct Token {
  int hops;
};
struct Next {
  hac::ActorRef next;
};

struct Link {
  using Handles = hac::Handles<Token, Next>;
  hac::ActorRef next;
  int* total;
  void on(const Next& n) { next = n.next; }
  void on(hac::Context& ctx, const Token& t) {
    ++*total;
    if (t.hops > 1) ctx.send(next, Token{t.hops - 1});
  }
};

int main() {
  hac::ActorSystem sys({.mode = hac::ClockMode::virtual_, .workers = 1});
  int total = 0;
  std::vector<hac::ActorRef> ring;
  for (int i = 0; i < 10; ++i) ring.push_back(sys.spawn<Link>(hac::ActorRef{}, &total));
  for (int i = 0; i < 10; ++i) sys.send(ring[i], Next{ring[(i + 1) % 10]});
  sys.send(ring[0], Token{100});
  sys.run();
  std::printf("hac_consumer: %d hops, virtual time %lld ns\n", total,
              static_cast<long long>(sys.now().count()));
  return total == 100 ? 0 : 1;
}

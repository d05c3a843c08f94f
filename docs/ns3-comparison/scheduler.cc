// ns-3 side of the hold and up-front workloads of iodsim's event_queues bench: the hold model
// (10,000 pending, 10 M events) and 1,000,000 events scheduled up front (scheduling included),
// with the same LCG delays.
//   g++ -O3 -std=c++17 -include cstring -include cstdint scheduler.cc -o scheduler -lns3-core
//   ./scheduler ns3::MapScheduler   (or ns3::HeapScheduler, ns3::CalendarScheduler)
#include "ns3/core-module.h"
#include <chrono>
#include <cstdio>
using namespace ns3;
static uint64_t st = 1; static uint64_t limit; static uint64_t count_ev = 0;
static inline uint64_t nxt(uint64_t s){ return s*6364136223846793005ULL+1442695040888963407ULL; }
static void Hold(uint64_t s){ count_ev++; if (Simulator::GetEventCount() + 10000 >= limit) return; uint64_t n = nxt(s); Simulator::Schedule(NanoSeconds((n>>33)%1000000), &Hold, n); }
static void Nop(){ count_ev++; }
int main(int argc, char** argv){
  std::string sched = argc > 1 ? argv[1] : "ns3::MapScheduler";
  ObjectFactory f; f.SetTypeId(sched); Simulator::SetScheduler(f);
  limit = 10000000;
  auto t0 = std::chrono::steady_clock::now();
  for (int i=0;i<10000;i++){ st = nxt(st); Simulator::Schedule(NanoSeconds((st>>33)%1000000), &Hold, st); } Simulator::Run(); auto t1 = std::chrono::steady_clock::now();
  double s = std::chrono::duration<double>(t1-t0).count();
  printf("%s hold 10k: %lu events %.3f s %.2f M/s\n", sched.c_str(), count_ev, s, count_ev/s/1e6);
  Simulator::Destroy(); Simulator::SetScheduler(f); count_ev = 0;
  t0 = std::chrono::steady_clock::now();
  uint64_t x = 7; for (int i=0;i<1000000;i++){ x = nxt(x); Simulator::Schedule(NanoSeconds((x>>24)%1000000000), &Nop); }
  Simulator::Run(); t1 = std::chrono::steady_clock::now();
  s = std::chrono::duration<double>(t1-t0).count();
  printf("%s 1M upfront: %lu events %.3f s %.2f M/s\n", sched.c_str(), count_ev, s, count_ev/s/1e6);
  Simulator::Destroy();
}

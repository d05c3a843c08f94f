// ns-3 side of iodsim's LTE cell comparison (helpers/src/lte_cell.rs, `cargo bench -p
// iodsim-helpers --bench lte_cell`): one eNB, N UEs at a distance on the x axis, Friis, no EPC
// (RLC saturation mode), the configuration of ns-3's own scheduler test suites (eNB 30 dBm NF
// 5 dB, UE 23 dBm NF 9 dB, uplink power control off, SRS UL CQI). Prints the RLC bytes received
// per UE in [start, stop) in each direction, the events executed and the wall time; writes ns-3's
// RLC, MAC and PHY statistics files (DlRlcStats.txt, ..., UlInterferenceStats.txt) in the
// working directory (their 1-UE 1000 m output is in tests/data/ns3/).
//   g++ -O2 -std=c++17 lte_cell.cc -o lte_cell -I/usr/include -lns3-lte -lns3-spectrum \
//       -lns3-mobility -lns3-network -lns3-core -lns3-propagation -lns3-antenna -lns3-internet \
//       -lns3-buildings -lns3-point-to-point -lns3-applications -lns3-virtual-net-device \
//       -lns3-fd-net-device -lns3-stats -lns3-config-store
//   ./lte_cell --ues=10 --distance=1000 --scheduler=ns3::PfFfMacScheduler --stop=10 --traces=0
//   ./lte_cell --distances=0,4800,6000,10000,20000 --scheduler=ns3::FdBetFfMacScheduler
#include "ns3/core-module.h"
#include "ns3/lte-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"

#include <chrono>
#include <cstdio>

using namespace ns3;

int
main(int argc, char** argv)
{
    uint32_t ues = 1;
    double distance = 0;
    double start = 0.3;
    double stop = 0.7;
    std::string scheduler = "ns3::PfFfMacScheduler";
    CommandLine cmd;
    cmd.AddValue("ues", "number of UEs", ues);
    cmd.AddValue("distance", "UE distance (m)", distance);
    std::string distances;
    cmd.AddValue("distances", "each UE's distance (m), comma-separated (overrides ues and distance)", distances);
    cmd.AddValue("scheduler", "scheduler type", scheduler);
    cmd.AddValue("start", "start of the measurement window (s)", start);
    cmd.AddValue("stop", "end of the simulation (s)", stop);
    bool traces = true;
    cmd.AddValue("traces", "write the MAC and PHY statistics files (off for timing)", traces);
    cmd.Parse(argc, argv);
    std::vector<double> at;
    for (size_t k = 0; !distances.empty() && k != std::string::npos;)
    {
        size_t comma = distances.find(',', k);
        at.push_back(std::stod(distances.substr(k, comma == std::string::npos ? comma : comma - k)));
        k = comma == std::string::npos ? comma : comma + 1;
    }
    if (!at.empty())
    {
        ues = at.size();
    }
    Config::SetDefault("ns3::LteUePhy::EnableUplinkPowerControl", BooleanValue(false));
    Config::SetDefault("ns3::LteUePhy::TxPower", DoubleValue(23.0));
    Config::SetDefault("ns3::LteHelper::UseIdealRrc", BooleanValue(true));
    Ptr<LteHelper> lte = CreateObject<LteHelper>();
    lte->SetAttribute("PathlossModel", StringValue("ns3::FriisSpectrumPropagationLossModel"));
    lte->SetSchedulerType(scheduler);
    lte->SetSchedulerAttribute("UlCqiFilter", EnumValue(FfMacScheduler::SRS_UL_CQI));
    NodeContainer enbNodes;
    NodeContainer ueNodes;
    enbNodes.Create(1);
    ueNodes.Create(ues);
    MobilityHelper mobility;
    mobility.SetMobilityModel("ns3::ConstantPositionMobilityModel");
    mobility.Install(enbNodes);
    mobility.Install(ueNodes);
    for (uint32_t i = 0; i < ues; i++)
    {
        double x = at.empty() ? distance : at[i];
        ueNodes.Get(i)->GetObject<MobilityModel>()->SetPosition(Vector(x, 0, 0));
    }
    NetDeviceContainer enbDevs = lte->InstallEnbDevice(enbNodes);
    NetDeviceContainer ueDevs = lte->InstallUeDevice(ueNodes);
    lte->Attach(ueDevs, enbDevs.Get(0));
    EpsBearer bearer(EpsBearer::GBR_CONV_VOICE);
    lte->ActivateDataRadioBearer(ueDevs, bearer);
    lte->EnableRlcTraces();
    if (traces)
    {
        lte->EnableMacTraces();
        lte->EnablePhyTraces();
    }
    Ptr<RadioBearerStatsCalculator> rlc = lte->GetRlcStats();
    rlc->SetAttribute("StartTime", TimeValue(Seconds(start)));
    rlc->SetAttribute("EpochDuration", TimeValue(Seconds(stop - start)));
    Simulator::Stop(Seconds(stop - 0.0001));
    auto t0 = std::chrono::steady_clock::now();
    Simulator::Run();
    double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (uint32_t i = 0; i < ues; i++)
    {
        uint64_t imsi = ueDevs.Get(i)->GetObject<LteUeNetDevice>()->GetImsi();
        std::printf("ue %u dl %lu ul %lu\n",
                    i,
                    (unsigned long)rlc->GetDlRxData(imsi, 3),
                    (unsigned long)rlc->GetUlRxData(imsi, 3));
    }
    std::printf("events %lu wall %.3f\n", (unsigned long)Simulator::GetEventCount(), wall);
    Simulator::Destroy();
    return 0;
}

// ns-3 side of iodsim's LTE radio environment map check (`tests/it/lte.rs`,
// `rem_matches_ns3`): two eNBs (0, 0) and (1000, 0) at the LteHelper defaults (Friis, 30 dBm,
// EARFCN 100, 25 blocks); a RadioEnvironmentMapHelper over x 0..1000, y -500..500 at 11 x 11
// points, z 1.5 m, written to rem.out (x, y, z, SINR of the strongest cell per line).
//   g++ -O2 -std=c++17 lte_rem.cc -o lte_rem -I/usr/include -lns3-lte -lns3-spectrum \
//       -lns3-mobility -lns3-network -lns3-core -lns3-propagation -lns3-antenna -lns3-internet \
//       -lns3-buildings -lns3-point-to-point -lns3-applications -lns3-virtual-net-device \
//       -lns3-fd-net-device -lns3-stats -lns3-config-store
#include "ns3/core-module.h"
#include "ns3/lte-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"

using namespace ns3;

int
main(int argc, char** argv)
{
    CommandLine cmd;
    cmd.Parse(argc, argv);
    Ptr<LteHelper> lte = CreateObject<LteHelper>();
    NodeContainer enbNodes;
    enbNodes.Create(2);
    MobilityHelper mobility;
    mobility.SetMobilityModel("ns3::ConstantPositionMobilityModel");
    mobility.Install(enbNodes);
    enbNodes.Get(1)->GetObject<MobilityModel>()->SetPosition(Vector(1000, 0, 0));
    lte->InstallEnbDevice(enbNodes);
    Ptr<RadioEnvironmentMapHelper> rem = CreateObject<RadioEnvironmentMapHelper>();
    rem->SetAttribute("ChannelPath", StringValue("/ChannelList/0"));
    rem->SetAttribute("OutputFile", StringValue("rem.out"));
    rem->SetAttribute("XMin", DoubleValue(0.0));
    rem->SetAttribute("XMax", DoubleValue(1000.0));
    rem->SetAttribute("XRes", UintegerValue(11));
    rem->SetAttribute("YMin", DoubleValue(-500.0));
    rem->SetAttribute("YMax", DoubleValue(500.0));
    rem->SetAttribute("YRes", UintegerValue(11));
    rem->SetAttribute("Z", DoubleValue(1.5));
    rem->Install();
    Simulator::Stop(Seconds(1));
    Simulator::Run();
    Simulator::Destroy();
    return 0;
}

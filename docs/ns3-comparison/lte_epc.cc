// ns-3 side of iodsim's LTE + EPC uplink benchmark (`cargo bench -p iodsim-helpers --bench
// lte_epc`): one eNB, N UEs at a distance on the x axis, each attached automatically with the
// EPC's default bearer and sending a UDP flow (1000-byte datagrams, --rate bit/s) to a remote
// host behind the PGW (10 Gb/s point-to-point link). Prints the datagrams the remote received
// per UE, the events executed and the wall time.
//   g++ -O2 -std=c++17 lte_epc.cc -o lte_epc -I/usr/include -lns3-lte -lns3-spectrum \
//       -lns3-mobility -lns3-network -lns3-core -lns3-propagation -lns3-antenna -lns3-internet \
//       -lns3-buildings -lns3-point-to-point -lns3-applications -lns3-virtual-net-device \
//       -lns3-fd-net-device -lns3-stats -lns3-config-store
//   ./lte_epc --ues=10 --distance=300 --rate=1000000 --stop=60
#include "ns3/applications-module.h"
#include "ns3/core-module.h"
#include "ns3/internet-module.h"
#include "ns3/lte-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"
#include "ns3/point-to-point-module.h"

#include <chrono>
#include <cstdio>

using namespace ns3;

int
main(int argc, char** argv)
{
    uint32_t ues = 10;
    double distance = 300;
    double rate = 1e6;
    double stop = 60;
    CommandLine cmd;
    cmd.AddValue("ues", "number of UEs", ues);
    cmd.AddValue("distance", "UE distance (m)", distance);
    cmd.AddValue("rate", "UDP rate per UE (bit/s)", rate);
    cmd.AddValue("stop", "end of the simulation (s)", stop);
    cmd.Parse(argc, argv);
    Ptr<LteHelper> lte = CreateObject<LteHelper>();
    Ptr<PointToPointEpcHelper> epc = CreateObject<PointToPointEpcHelper>();
    lte->SetEpcHelper(epc);
    Ptr<Node> pgw = epc->GetPgwNode();
    NodeContainer remoteContainer;
    remoteContainer.Create(1);
    Ptr<Node> remote = remoteContainer.Get(0);
    InternetStackHelper internet;
    internet.Install(remoteContainer);
    PointToPointHelper p2p;
    p2p.SetDeviceAttribute("DataRate", DataRateValue(DataRate("10Gb/s")));
    p2p.SetChannelAttribute("Delay", TimeValue(Seconds(0)));
    NetDeviceContainer backbone = p2p.Install(pgw, remote);
    Ipv4AddressHelper addresses;
    addresses.SetBase("1.0.0.0", "255.0.0.0");
    Ipv4InterfaceContainer backboneIfaces = addresses.Assign(backbone);
    Ipv4StaticRoutingHelper routing;
    routing.GetStaticRouting(remote->GetObject<Ipv4>())
        ->AddNetworkRouteTo(Ipv4Address("7.0.0.0"), Ipv4Mask("255.0.0.0"), 1);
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
        ueNodes.Get(i)->GetObject<MobilityModel>()->SetPosition(Vector(distance, 0, 0));
    }
    NetDeviceContainer enbDevs = lte->InstallEnbDevice(enbNodes);
    NetDeviceContainer ueDevs = lte->InstallUeDevice(ueNodes);
    internet.Install(ueNodes);
    epc->AssignUeIpv4Address(ueDevs);
    for (uint32_t i = 0; i < ues; i++)
    {
        routing.GetStaticRouting(ueNodes.Get(i)->GetObject<Ipv4>())
            ->SetDefaultRoute(epc->GetUeDefaultGatewayAddress(), 1);
    }
    lte->Attach(ueDevs);
    std::vector<Ptr<UdpServer>> servers;
    for (uint32_t i = 0; i < ues; i++)
    {
        uint16_t port = 10000 + i;
        UdpServerHelper server(port);
        ApplicationContainer s = server.Install(remote);
        servers.push_back(DynamicCast<UdpServer>(s.Get(0)));
        UdpClientHelper client(backboneIfaces.GetAddress(1), port);
        client.SetAttribute("Interval", TimeValue(Seconds(1000 * 8 / rate)));
        client.SetAttribute("MaxPackets", UintegerValue(1000000000));
        client.SetAttribute("PacketSize", UintegerValue(1000));
        ApplicationContainer c = client.Install(ueNodes.Get(i));
        c.Start(Seconds(1.0));
    }
    Simulator::Stop(Seconds(stop));
    auto t0 = std::chrono::steady_clock::now();
    Simulator::Run();
    double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (uint32_t i = 0; i < ues; i++)
    {
        std::printf("ue %u received %lu\n", i, (unsigned long)servers[i]->GetReceived());
    }
    std::printf("events %lu wall %.3f\n", (unsigned long)Simulator::GetEventCount(), wall);
    Simulator::Destroy();
    return 0;
}

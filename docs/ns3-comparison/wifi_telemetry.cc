// ns-3 side of the comparison with iodsim's `wifi_telemetry` bench: 100 Wi-Fi stations (802.11a,
// ConstantRate 12/6 Mb/s) each sending a 200-byte UDP datagram every 100 ms to one AP for 60 s.
//   g++ -O2 -std=c++17 -DNS3_LOG_ENABLE wifi_telemetry.cc -o wifi_telemetry -I/usr/include -lns3-applications -lns3-internet -lns3-wifi -lns3-mobility -lns3-propagation -lns3-network -lns3-core
// (Debian builds ns-3 with logging compiled in; -DNS3_LOG_ENABLE makes UdpClient's layout match.)
#include "ns3/core-module.h"
#include "ns3/network-module.h"
#include "ns3/internet-module.h"
#include "ns3/wifi-module.h"
#include "ns3/mobility-module.h"
#include "ns3/applications-module.h"
#include "ns3/propagation-module.h"

#include <chrono>
#include <cmath>
#include <iostream>

using namespace ns3;

int
main(int argc, char* argv[])
{
    // Default 62 s = the specified setup (clients stop at 62 s, simulation stops at 62.1 s).
    double trafficEnd = 62.0;
    CommandLine cmd(__FILE__);
    cmd.AddValue("trafficEnd", "client stop time [s]; simulator stops at trafficEnd+0.1 s", trafficEnd);
    cmd.Parse(argc, argv);

    auto t0 = std::chrono::steady_clock::now();

    NodeContainer ap;
    ap.Create(1);
    NodeContainer stas;
    stas.Create(100);

    // Mobility
    MobilityHelper mobility;
    mobility.SetMobilityModel("ns3::ConstantPositionMobilityModel");
    Ptr<ListPositionAllocator> apPos = CreateObject<ListPositionAllocator>();
    apPos->Add(Vector(0.0, 0.0, 0.0));
    mobility.SetPositionAllocator(apPos);
    mobility.Install(ap);
    Ptr<ListPositionAllocator> staPos = CreateObject<ListPositionAllocator>();
    for (uint32_t i = 0; i < 100; ++i)
    {
        double a = 2.0 * M_PI * i / 100.0;
        staPos->Add(Vector(20.0 * std::cos(a), 20.0 * std::sin(a), 0.0));
    }
    mobility.SetPositionAllocator(staPos);
    mobility.Install(stas);

    // PHY / channel
    YansWifiChannelHelper channel = YansWifiChannelHelper::Default();
    YansWifiPhyHelper phy;
    phy.SetChannel(channel.Create());

    WifiHelper wifi;
    wifi.SetStandard(WIFI_STANDARD_80211a);
    wifi.SetRemoteStationManager("ns3::ConstantRateWifiManager",
                                 "DataMode", StringValue("OfdmRate12Mbps"),
                                 "ControlMode", StringValue("OfdmRate6Mbps"));

    WifiMacHelper mac;
    Ssid ssid("telemetry");
    // AP device first, then stations
    mac.SetType("ns3::ApWifiMac", "Ssid", SsidValue(ssid));
    NetDeviceContainer apDev = wifi.Install(phy, mac, ap);
    mac.SetType("ns3::StaWifiMac", "Ssid", SsidValue(ssid));
    NetDeviceContainer staDevs = wifi.Install(phy, mac, stas);

    // Internet
    InternetStackHelper stack;
    stack.Install(ap);
    stack.Install(stas);
    Ipv4AddressHelper address;
    address.SetBase("10.1.0.0", "255.255.0.0");
    Ipv4InterfaceContainer apIf = address.Assign(apDev);   // 10.1.0.1
    Ipv4InterfaceContainer staIf = address.Assign(staDevs); // 10.1.0.2 ..

    // Applications
    UdpServerHelper server(9);
    ApplicationContainer serverApps = server.Install(ap.Get(0));
    serverApps.Start(Seconds(0));

    for (uint32_t i = 0; i < 100; ++i)
    {
        UdpClientHelper client(Ipv4Address("10.1.0.1"), 9);
        client.SetAttribute("MaxPackets", UintegerValue(600));
        client.SetAttribute("Interval", TimeValue(Time("100ms")));
        client.SetAttribute("PacketSize", UintegerValue(200));
        ApplicationContainer c = client.Install(stas.Get(i));
        c.Start(Seconds(2) + MilliSeconds(i));
        c.Stop(Seconds(trafficEnd));
    }

    Simulator::Stop(Seconds(trafficEnd + 0.1));
    auto t1 = std::chrono::steady_clock::now();
    Simulator::Run();
    auto t2 = std::chrono::steady_clock::now();

    Ptr<UdpServer> srv = DynamicCast<UdpServer>(serverApps.Get(0));
    std::cout << "apAddress=" << apIf.GetAddress(0) << std::endl;
    std::cout << "trafficEnd_s=" << trafficEnd << " simStop_s=" << trafficEnd + 0.1 << std::endl;
    std::cout << "received=" << srv->GetReceived() << std::endl;
    std::cout << "lost(seq-gap estimate)=" << srv->GetLost() << std::endl;
    std::cout << "events=" << Simulator::GetEventCount() << std::endl;
    std::cout << "setup_wall_s=" << std::chrono::duration<double>(t1 - t0).count()
              << " run_wall_s=" << std::chrono::duration<double>(t2 - t1).count() << std::endl;
    Simulator::Destroy();
    return 0;
}

// ns-3 side of iodsim's association-storm comparison (tests/it/wifi_fidelity.rs, the `wifi_assoc`
// bench): N stations and one access point all start at t = 0 (paper_s1's Wi-Fi settings:
// 802.11n at 2.4 GHz, ConstantRateWifiManager at DsssRate1Mbps, Friis loss, default MAC
// attributes, passive scanning); prints when the last station associated, how many stations
// did, how many association requests and responses were sent, and how many requests the AP
// received. (ns-3.37 aborts in some runs
// with many stations, "No BSSID set for the link on which the (Re)Association Request is to be
// sent": an association request timer that fires after the station went back to scanning; such
// runs are left out.)
//   g++ -O2 -std=c++17 -DNS3_LOG_ENABLE wifi_assoc.cc -o wifi_assoc -I/usr/include -lns3-wifi -lns3-mobility -lns3-propagation -lns3-network -lns3-core
//   ./wifi_assoc --n=30 --run=1
// Options: --n stations, --distance (m, a circle around the AP), --run (RngRun), --stop (s),
// --verbose (print every management and data frame sent).
#include "ns3/core-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"
#include "ns3/propagation-module.h"
#include "ns3/wifi-module.h"

#include <cmath>
#include <iostream>
#include <set>

using namespace ns3;

static uint32_t g_requests = 0;
static uint32_t g_responses = 0;
static uint32_t g_associated = 0;
static double g_last = 0.0;

static bool g_verbose = false;

static void
SnifferTx(std::string context, Ptr<const Packet> p, uint16_t, WifiTxVector, MpduInfo, uint16_t)
{
    WifiMacHeader h;
    p->PeekHeader(h);
    if (g_verbose && (h.IsMgt() || h.IsData()))
    {
        auto a = context.find("/NodeList/") + 10;
        std::cout << Simulator::Now().As(Time::MS) << " node "
                  << context.substr(a, context.find('/', a) - a) << " " << h.GetTypeString()
                  << " retry " << h.IsRetry() << "\n";
    }
    if (h.IsAssocReq())
    {
        g_requests++;
    }
    else if (h.IsAssocResp())
    {
        g_responses++;
    }
}

static std::set<std::string> g_stations;

// The first association of each station counts (a station that loses its AP and associates
// again is counted once, at its first).
static uint32_t g_requests_received = 0;

// An association request the AP's PHY received correctly.
static void
ApRx(Ptr<const Packet> p, uint16_t, WifiTxVector, MpduInfo, SignalNoiseDbm, uint16_t)
{
    WifiMacHeader h;
    p->PeekHeader(h);
    if (h.IsAssocReq())
    {
        g_requests_received++;
    }
}

static void
Associated(std::string context, Mac48Address)
{
    std::string node = context.substr(0, context.find("/DeviceList"));
    if (g_stations.insert(node).second)
    {
        g_associated++;
        g_last = Simulator::Now().GetSeconds();
    }
}

int
main(int argc, char* argv[])
{
    uint32_t n = 30;
    uint32_t run = 1;
    double distance = 10.0;
    double stop = 5.0;
    CommandLine cmd(__FILE__);
    cmd.AddValue("n", "stations", n);
    cmd.AddValue("distance", "distance of the stations from the AP (m)", distance);
    cmd.AddValue("run", "RngRun", run);
    cmd.AddValue("stop", "end of the run (s)", stop);
    cmd.AddValue("verbose", "print every management and data frame sent", g_verbose);
    cmd.Parse(argc, argv);
    RngSeedManager::SetRun(run);

    NodeContainer ap(1);
    NodeContainer stas(n);
    MobilityHelper mobility;
    mobility.SetMobilityModel("ns3::ConstantPositionMobilityModel");
    Ptr<ListPositionAllocator> pos = CreateObject<ListPositionAllocator>();
    pos->Add(Vector(0.0, 0.0, 0.0));
    for (uint32_t i = 0; i < n; ++i)
    {
        double a = 2.0 * M_PI * i / n;
        pos->Add(Vector(distance * std::cos(a), distance * std::sin(a), 0.0));
    }
    mobility.SetPositionAllocator(pos);
    mobility.Install(ap);
    mobility.Install(stas);

    YansWifiChannelHelper channel;
    channel.SetPropagationDelay("ns3::ConstantSpeedPropagationDelayModel");
    channel.AddPropagationLoss("ns3::FriisPropagationLossModel", "Frequency", DoubleValue(2.412e9));
    YansWifiPhyHelper phy;
    phy.SetChannel(channel.Create());
    phy.Set("ChannelSettings", StringValue("{0, 0, BAND_2_4GHZ, 0}"));
    WifiHelper wifi;
    wifi.SetStandard(WIFI_STANDARD_80211n);
    wifi.SetRemoteStationManager("ns3::ConstantRateWifiManager",
                                 "DataMode",
                                 StringValue("DsssRate1Mbps"),
                                 "ControlMode",
                                 StringValue("DsssRate1Mbps"));
    WifiMacHelper mac;
    Ssid ssid("storm");
    mac.SetType("ns3::StaWifiMac", "Ssid", SsidValue(ssid));
    wifi.Install(phy, mac, stas);
    mac.SetType("ns3::ApWifiMac", "Ssid", SsidValue(ssid));
    wifi.Install(phy, mac, ap);

    Config::Connect("/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Phy/MonitorSnifferTx",
                                  MakeCallback(&SnifferTx));
    Config::Connect("/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Mac/$ns3::StaWifiMac/Assoc",
        MakeCallback(&Associated));
    Config::ConnectWithoutContext(
        "/NodeList/0/DeviceList/0/$ns3::WifiNetDevice/Phy/MonitorSnifferRx",
        MakeCallback(&ApRx));
    Simulator::Stop(Seconds(stop));
    Simulator::Run();
    std::cout << "associated " << g_associated << "\n";
    std::cout << "last_associated_s " << g_last << "\n";
    std::cout << "assoc_requests " << g_requests << "\n";
    std::cout << "assoc_responses " << g_responses << "\n";
    std::cout << "requests_received " << g_requests_received << "\n";
    Simulator::Destroy();
    return 0;
}

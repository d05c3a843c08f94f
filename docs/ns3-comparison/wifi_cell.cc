// ns-3 side of iodsim's Wi-Fi fidelity comparisons (tests/it/wifi_fidelity.rs and the
// `wifi_cell` bench): one access point and N stations, each station sending UDP datagrams to the
// AP as fast as offered; prints the goodput at the AP in a window, the data-frame transmission
// attempts of the stations and the share of them the AP received (1 - that is the collision
// probability when nothing else is lost), and the data modes the stations used.
//   g++ -O2 -std=c++17 -DNS3_LOG_ENABLE wifi_cell.cc -o wifi_cell -I/usr/include -lns3-applications -lns3-internet -lns3-wifi -lns3-mobility -lns3-propagation -lns3-network -lns3-core
// Examples:
//   ./wifi_cell --standard=80211b --manager=constant --mode=DsssRate1Mbps --n=10
//   ./wifi_cell --standard=80211a --manager=ideal --n=1 --distance=300 --rate=30e6
// Options: --standard 80211a|80211b|80211g|80211n-2.4|80211n-5|80211ac|80211ax-5|80211ax-2.4,
// --width (MHz, 0: the standard's default), --manager constant|ideal|minstrel|minstrelht, --mode (data mode
// of constant), --n stations, --distance (m, stations on a circle of that radius around the AP),
// --rate (offered bit/s per station), --size (UDP payload bytes), --rts (RtsCtsThreshold),
// --loss friis|logdistance, --frequency (Hz, of the Friis model; 0: the band's first channel),
// --start/--stop (s, the measuring window), --maxdelay (ms, the MAC queues' MaxDelay),
// --run (RngRun).
// Aggregation (A-MPDU, A-MSDU) is switched off: iodsim does not model it.
#include "ns3/applications-module.h"
#include "ns3/core-module.h"
#include "ns3/internet-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"
#include "ns3/propagation-module.h"
#include "ns3/wifi-module.h"

#include <cmath>
#include <iostream>
#include <map>

using namespace ns3;

static double g_start = 2.0;
static double g_stop = 6.0;
static uint64_t g_attempts = 0;
static std::map<std::string, uint64_t> g_diag;
static uint32_t NodeOfCtx(const std::string& c) { return std::stoul(c.substr(10, c.find('/', 10) - 10)); }
static std::string FrameType(Ptr<const Packet> p)
{
    WifiMacHeader h;
    p->PeekHeader(h);
    if (h.IsAck()) return "Ack";
    if (h.IsData()) return "Data";
    if (h.IsBeacon()) return "Beacon";
    return "Other";
}
static void DiagDrop(std::string context, Ptr<const Packet> p, WifiPhyRxfailureReason r)
{
    if (Simulator::Now() < Seconds(g_start)) return;
    std::ostringstream k;
    k << "drop " << (NodeOfCtx(context) == 0 ? "ap " : "sta ") << FrameType(p) << " " << r;
    g_diag[k.str()]++;
}
static void DiagTx(std::string context, Ptr<const Packet> p, uint16_t, WifiTxVector, MpduInfo, uint16_t)
{
    if (Simulator::Now() < Seconds(g_start)) return;
    g_diag[std::string("tx ") + (NodeOfCtx(context) == 0 ? "ap " : "sta ") + FrameType(p)]++;
}
static void DiagRx(std::string context, Ptr<const Packet> p, uint16_t, WifiTxVector, MpduInfo, SignalNoiseDbm, uint16_t)
{
    if (Simulator::Now() < Seconds(g_start)) return;
    g_diag[std::string("rx ") + (NodeOfCtx(context) == 0 ? "ap " : "sta ") + FrameType(p)]++;
}
static uint64_t g_received = 0;
static std::map<std::string, uint64_t> g_modes;

static bool
InWindow()
{
    double t = Simulator::Now().GetSeconds();
    return t >= g_start && t < g_stop;
}

static uint32_t
NodeOf(const std::string& context)
{
    auto a = context.find("/NodeList/") + 10;
    return std::stoul(context.substr(a, context.find('/', a) - a));
}

// Every transmission: a data frame sent by a station counts as an attempt.
static void
SnifferTx(std::string context,
          Ptr<const Packet> p,
          uint16_t,
          WifiTxVector tx,
          MpduInfo,
          uint16_t)
{
    if (NodeOf(context) == 0 || !InWindow())
    {
        return;
    }
    WifiMacHeader h;
    p->PeekHeader(h);
    if (h.IsData())
    {
        g_attempts++;
        g_modes[tx.GetMode().GetUniqueName()]++;
    }
}

// A data frame the AP's PHY received correctly.
static void
ApRx(Ptr<const Packet> p, uint16_t, WifiTxVector, MpduInfo, SignalNoiseDbm, uint16_t)
{
    if (!InWindow())
    {
        return;
    }
    WifiMacHeader h;
    p->PeekHeader(h);
    if (h.IsData())
    {
        g_received++;
    }
}

static uint64_t g_bytes_at_start = 0;

int
main(int argc, char* argv[])
{
    std::string standard = "80211b";
    std::string manager = "constant";
    std::string mode = "DsssRate1Mbps";
    std::string loss = "logdistance";
    uint32_t n = 1;
    uint32_t width = 0;
    double distance = 10.0;
    double rate = 1.65e6;
    uint32_t size = 1000;
    uint32_t rts = 65535;
    uint32_t run = 1;
    double frequency = 0;
    double maxDelayMs = 500;
    CommandLine cmd(__FILE__);
    cmd.AddValue("standard", "802.11 standard", standard);
    cmd.AddValue("width", "channel width (MHz), 0 for the default", width);
    cmd.AddValue("manager", "constant, ideal, minstrel or minstrelht", manager);
    cmd.AddValue("mode", "data mode of the constant-rate manager", mode);
    cmd.AddValue("loss", "friis or logdistance", loss);
    cmd.AddValue("frequency", "Friis frequency (Hz), 0 for the band's first channel", frequency);
    cmd.AddValue("n", "stations", n);
    cmd.AddValue("distance", "distance of the stations from the AP (m)", distance);
    cmd.AddValue("rate", "offered load per station (bit/s)", rate);
    cmd.AddValue("size", "UDP payload (bytes)", size);
    cmd.AddValue("rts", "RtsCtsThreshold", rts);
    cmd.AddValue("start", "start of the measuring window (s)", g_start);
    cmd.AddValue("stop", "end of the measuring window (s)", g_stop);
    cmd.AddValue("run", "RngRun", run);
    bool diag = false;
    cmd.AddValue("diag", "print the frames sent, received and dropped per side, type and reason", diag);
    cmd.AddValue("maxdelay", "MaxDelay of the Wi-Fi MAC queues (ms)", maxDelayMs);
    cmd.Parse(argc, argv);
    RngSeedManager::SetRun(run);
    Config::SetDefault("ns3::WifiRemoteStationManager::RtsCtsThreshold", UintegerValue(rts));
    Config::SetDefault("ns3::WifiMacQueue::MaxDelay", TimeValue(MilliSeconds(maxDelayMs)));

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

    WifiHelper wifi;
    std::map<std::string, WifiStandard> standards = {
        {"80211a", WIFI_STANDARD_80211a},
        {"80211b", WIFI_STANDARD_80211b},
        {"80211g", WIFI_STANDARD_80211g},
        {"80211n-2.4", WIFI_STANDARD_80211n},
        {"80211n-5", WIFI_STANDARD_80211n},
        {"80211ac", WIFI_STANDARD_80211ac},
        {"80211ax-5", WIFI_STANDARD_80211ax},
        {"80211ax-2.4", WIFI_STANDARD_80211ax},
    };
    wifi.SetStandard(standards.at(standard));
    YansWifiChannelHelper channel;
    channel.SetPropagationDelay("ns3::ConstantSpeedPropagationDelayModel");
    bool band24 = standard == "80211b" || standard == "80211g" || standard == "80211n-2.4" ||
                  standard == "80211ax-2.4";
    if (frequency == 0)
    {
        frequency = band24 ? 2.412e9 : 5.18e9;
    }
    if (loss == "friis")
    {
        channel.AddPropagationLoss("ns3::FriisPropagationLossModel",
                                   "Frequency",
                                   DoubleValue(frequency));
    }
    else
    {
        channel.AddPropagationLoss("ns3::LogDistancePropagationLossModel");
    }
    YansWifiPhyHelper phy;
    phy.SetChannel(channel.Create());
    if (standard == "80211n-2.4" || standard == "80211ax-2.4")
    {
        phy.Set("ChannelSettings", StringValue("{0, " + std::to_string(width) + ", BAND_2_4GHZ, 0}"));
    }
    else if (width != 0 || standard == "80211n-5" || standard == "80211ax-5")
    {
        phy.Set("ChannelSettings", StringValue("{0, " + std::to_string(width) + ", BAND_5GHZ, 0}"));
    }
    if (manager == "constant")
    {
        wifi.SetRemoteStationManager("ns3::ConstantRateWifiManager",
                                     "DataMode",
                                     StringValue(mode),
                                     "ControlMode",
                                     StringValue(mode));
    }
    else if (manager == "ideal")
    {
        wifi.SetRemoteStationManager("ns3::IdealWifiManager");
    }
    else if (manager == "minstrelht")
    {
        wifi.SetRemoteStationManager("ns3::MinstrelHtWifiManager");
    }
    else
    {
        wifi.SetRemoteStationManager("ns3::MinstrelWifiManager");
    }
    WifiMacHelper mac;
    Ssid ssid("cell");
    mac.SetType("ns3::StaWifiMac",
                "Ssid",
                SsidValue(ssid),
                "BE_MaxAmpduSize",
                UintegerValue(0),
                "BE_MaxAmsduSize",
                UintegerValue(0));
    NetDeviceContainer devices = wifi.Install(phy, mac, stas);
    mac.SetType("ns3::ApWifiMac",
                "Ssid",
                SsidValue(ssid),
                "BE_MaxAmpduSize",
                UintegerValue(0),
                "BE_MaxAmsduSize",
                UintegerValue(0));
    NetDeviceContainer apDevice = wifi.Install(phy, mac, ap);

    InternetStackHelper internet;
    internet.Install(ap);
    internet.Install(stas);
    Ipv4AddressHelper addresses("10.1.0.0", "255.255.0.0");
    Ipv4InterfaceContainer apIf = addresses.Assign(apDevice);
    addresses.Assign(devices);

    UdpServerHelper server(9);
    ApplicationContainer serverApp = server.Install(ap.Get(0));
    serverApp.Start(Seconds(0.0));
    Ptr<UdpServer> udpServer = DynamicCast<UdpServer>(serverApp.Get(0));
    for (uint32_t i = 0; i < n; ++i)
    {
        UdpClientHelper client(apIf.GetAddress(0), 9);
        client.SetAttribute("MaxPackets", UintegerValue(4294967295u));
        client.SetAttribute("Interval", TimeValue(Seconds(size * 8.0 / rate)));
        client.SetAttribute("PacketSize", UintegerValue(size));
        ApplicationContainer app = client.Install(stas.Get(i));
        app.Start(Seconds(1.0 + 0.001 * i));
        app.Stop(Seconds(g_stop));
    }

    Config::Connect("/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Phy/MonitorSnifferTx",
                    MakeCallback(&SnifferTx));
    Config::ConnectWithoutContext(
        "/NodeList/0/DeviceList/0/$ns3::WifiNetDevice/Phy/MonitorSnifferRx",
        MakeCallback(&ApRx));
    if (diag)
    {
        // What each side sent, received and dropped from the window's start (--diag=1).
        const std::string phys = "/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Phy/";
        Config::Connect(phys + "PhyRxDrop", MakeCallback(&DiagDrop));
        Config::Connect(phys + "MonitorSnifferTx", MakeCallback(&DiagTx));
        Config::Connect(phys + "MonitorSnifferRx", MakeCallback(&DiagRx));
    }
    Simulator::Schedule(Seconds(g_start), [udpServer]() {
        g_bytes_at_start = udpServer->GetReceived();
    });
    uint64_t packets = 0;
    Simulator::Schedule(Seconds(g_stop), [udpServer, &packets]() {
        packets = udpServer->GetReceived() - g_bytes_at_start;
    });
    Simulator::Stop(Seconds(g_stop + 0.01));
    Simulator::Run();
    double goodput = packets * size * 8.0 / (g_stop - g_start) / 1e6;
    for (auto& kv : g_diag) std::cout << kv.first << ": " << kv.second << "\n";
    std::cout << "goodput_mbps " << goodput << "\n";
    std::cout << "attempts " << g_attempts << "\n";
    std::cout << "received " << g_received << "\n";
    std::cout << "collision_probability "
              << (g_attempts ? 1.0 - double(g_received) / g_attempts : 0.0) << "\n";
    for (auto& [m, c] : g_modes)
    {
        std::cout << "mode " << m << " " << c << "\n";
    }
    Simulator::Destroy();
    return 0;
}

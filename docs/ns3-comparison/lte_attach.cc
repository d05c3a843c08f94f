// ns-3 side of iodsim's LTE attachment check: N UEs, one or two eNBs, manual
// (Attach(ue, enb)) or automatic (Attach(ue)) attachment, ideal or real RRC. Prints every UE
// RRC state transition, random access success and connection establishment with its time, and
// the UE PHY's RSRP/RSRQ reports; with --bearer=1 (a data radio bearer per UE, so the eNB
// reconfigures the connection with its measurement configuration) every measurement report
// the eNBs receive: measId, the serving cell's RSRP and RSRQ ranges, each neighbour's.
//   g++ -O2 -std=c++17 lte_attach.cc -o lte_attach -I/usr/include -lns3-lte -lns3-spectrum \
//       -lns3-mobility -lns3-network -lns3-core -lns3-propagation -lns3-antenna -lns3-internet \
//       -lns3-buildings -lns3-point-to-point -lns3-applications -lns3-virtual-net-device \
//       -lns3-fd-net-device -lns3-stats -lns3-config-store
//   ./lte_attach --ues=3 --enbs=2 --auto=1 --ideal=1 --stop=1
#include "ns3/core-module.h"
#include "ns3/lte-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"
#include "ns3/point-to-point-epc-helper.h"

#include <cstdio>

using namespace ns3;

static void
State(std::string, uint64_t imsi, uint16_t cell, uint16_t rnti, LteUeRrc::State from, LteUeRrc::State to)
{
    std::printf("%.6f state imsi %lu cell %u rnti %u %s -> %s\n",
                Simulator::Now().GetSeconds(), (unsigned long)imsi, cell, rnti,
                LteUeRrc::ToString(from).c_str(), LteUeRrc::ToString(to).c_str());
}

static void
Ra(std::string, uint64_t imsi, uint16_t cell, uint16_t rnti)
{
    std::printf("%.6f ra_ok imsi %lu cell %u rnti %u\n", Simulator::Now().GetSeconds(), (unsigned long)imsi, cell, rnti);
}

static void
Conn(std::string, uint64_t imsi, uint16_t cell, uint16_t rnti)
{
    std::printf("%.6f connected imsi %lu cell %u rnti %u\n", Simulator::Now().GetSeconds(), (unsigned long)imsi, cell, rnti);
}

static void
Nas(std::string, EpcUeNas::State from, EpcUeNas::State to)
{
    std::printf("%.6f nas %d -> %d\n", Simulator::Now().GetSeconds(), from, to);
}

static void
Rlf(std::string, uint64_t imsi, uint16_t cell, uint16_t rnti)
{
    std::printf("%.6f rlf imsi %lu cell %u rnti %u\n", Simulator::Now().GetSeconds(), (unsigned long)imsi, cell, rnti);
}

static void
Meas(std::string, uint16_t rnti, uint16_t cell, double rsrp, double rsrq, bool serving, uint8_t)
{
    std::printf("%.6f meas rnti %u cell %u rsrp %.6f rsrq %.6f serving %d\n",
                Simulator::Now().GetSeconds(), rnti, cell, rsrp, rsrq, serving);
}

static void
MeasReport(std::string, uint64_t imsi, uint16_t cell, uint16_t rnti, LteRrcSap::MeasurementReport r)
{
    const auto& m = r.measResults;
    std::printf("%.6f measrep imsi %lu cell %u rnti %u measId %u pcell %u %u",
                Simulator::Now().GetSeconds(), (unsigned long)imsi, cell, rnti, m.measId,
                m.measResultPCell.rsrpResult, m.measResultPCell.rsrqResult);
    for (const auto& n : m.measResultListEutra)
    {
        std::printf(" | %u %u %u", n.physCellId, n.rsrpResult, n.rsrqResult);
    }
    std::printf("\n");
}

static void
Reconf(std::string, uint64_t imsi, uint16_t cell, uint16_t rnti)
{
    std::printf("%.6f reconf imsi %lu cell %u rnti %u\n", Simulator::Now().GetSeconds(), (unsigned long)imsi, cell, rnti);
}

int
main(int argc, char** argv)
{
    uint32_t ues = 1;
    uint32_t enbs = 1;
    bool automatic = false;
    bool ideal = true;
    double distance = 500;
    double stop = 1;
    double away = -1;
    bool epc = false;
    CommandLine cmd;
    cmd.AddValue("ues", "number of UEs", ues);
    cmd.AddValue("enbs", "number of eNBs (1000 m apart)", enbs);
    cmd.AddValue("auto", "automatic attachment (cell search)", automatic);
    cmd.AddValue("ideal", "ideal RRC", ideal);
    cmd.AddValue("distance", "UE distance from eNB 0 (m)", distance);
    cmd.AddValue("stop", "end (s)", stop);
    cmd.AddValue("epc", "with a point-to-point EPC (needed for --auto)", epc);
    cmd.AddValue("away", "when UE 0 jumps 200 km away (s; negative: never)", away);
    bool bearer = false;
    cmd.AddValue("bearer", "a data radio bearer per UE (no EPC)", bearer);
    cmd.Parse(argc, argv);
    Config::SetDefault("ns3::LteHelper::UseIdealRrc", BooleanValue(ideal));
    Ptr<LteHelper> lte = CreateObject<LteHelper>();
    if (epc || automatic)
    {
        lte->SetEpcHelper(CreateObject<PointToPointEpcHelper>());
    }
    NodeContainer enbNodes;
    NodeContainer ueNodes;
    enbNodes.Create(enbs);
    ueNodes.Create(ues);
    MobilityHelper mobility;
    mobility.SetMobilityModel("ns3::ConstantPositionMobilityModel");
    mobility.Install(enbNodes);
    mobility.Install(ueNodes);
    for (uint32_t i = 0; i < enbs; i++)
    {
        enbNodes.Get(i)->GetObject<MobilityModel>()->SetPosition(Vector(1000.0 * i, 0, 0));
    }
    for (uint32_t i = 0; i < ues; i++)
    {
        ueNodes.Get(i)->GetObject<MobilityModel>()->SetPosition(Vector(distance, 0, 0));
    }
    NetDeviceContainer enbDevs = lte->InstallEnbDevice(enbNodes);
    NetDeviceContainer ueDevs = lte->InstallUeDevice(ueNodes);
    if (automatic)
    {
        lte->Attach(ueDevs);
    }
    else
    {
        lte->Attach(ueDevs, enbDevs.Get(0));
    }
    if (bearer)
    {
        lte->ActivateDataRadioBearer(ueDevs, EpsBearer(EpsBearer::GBR_CONV_VOICE));
    }
    Config::Connect("/NodeList/*/DeviceList/*/LteEnbRrc/RecvMeasurementReport", MakeCallback(&MeasReport));
    Config::Connect("/NodeList/*/DeviceList/*/LteUeRrc/ConnectionReconfiguration", MakeCallback(&Reconf));
    Config::Connect("/NodeList/*/DeviceList/*/LteUeRrc/StateTransition", MakeCallback(&State));
    Config::Connect("/NodeList/*/DeviceList/*/LteUeRrc/RandomAccessSuccessful", MakeCallback(&Ra));
    Config::Connect("/NodeList/*/DeviceList/*/LteUeRrc/ConnectionEstablished", MakeCallback(&Conn));
    if (away >= 0)
    {
        Ptr<MobilityModel> m = ueNodes.Get(0)->GetObject<MobilityModel>();
        Simulator::Schedule(Seconds(away), &MobilityModel::SetPosition, m, Vector(200000, 0, 0));
    }
    Config::Connect("/NodeList/*/DeviceList/*/LteUeRrc/RadioLinkFailure", MakeCallback(&Rlf));
    Config::Connect("/NodeList/*/DeviceList/*/$ns3::LteUeNetDevice/EpcUeNas/StateTransition",
                    MakeCallback(&Nas));
    Config::Connect("/NodeList/*/DeviceList/*/ComponentCarrierMapUe/*/LteUePhy/ReportUeMeasurements",
                    MakeCallback(&Meas));
    Simulator::Stop(Seconds(stop));
    Simulator::Run();
    Simulator::Destroy();
    return 0;
}

// ns-3 side of iodsim's MIESM error-model check (models/src/lte/mi_error_model.rs tests):
// prints ns-3.37's LteMiErrorModel results for a fixed set of cases, one per line:
//   tb <mcs> <size bytes> <n rb> <sinr dB> <tbler> <mi>
//   pdcch <sinr dB> <error rate>
//   cqi <model> <rbg size> <sinr dB of block i = base + 0.5 i> <CQI of block 0> ... (25 blocks)
//   g++ -O2 -std=c++17 lte_mi_error.cc -o lte_mi_error -I/usr/include -lns3-lte -lns3-spectrum -lns3-core -lns3-network
#include "ns3/core-module.h"
#include "ns3/lte-amc.h"
#include "ns3/lte-mi-error-model.h"
#include "ns3/lte-spectrum-value-helper.h"

#include <cmath>
#include <cstdio>

using namespace ns3;

int
main()
{
    Ptr<SpectrumModel> model = LteSpectrumValueHelper::GetSpectrumModel(100, 25);
    Ptr<LteAmc> amc = CreateObject<LteAmc>();
    const int mcsList[] = {0, 4, 9, 10, 13, 16, 17, 22, 28};
    const int rbList[] = {1, 6, 25};
    for (int mcs : mcsList)
    {
        for (int nrb : rbList)
        {
            uint16_t size = amc->GetDlTbSizeFromMcs(mcs, nrb) / 8;
            for (double snr = -10.0; snr <= 30.0; snr += 0.5)
            {
                SpectrumValue sinr(model);
                sinr = std::pow(10.0, snr / 10.0);
                std::vector<int> map;
                for (int i = 0; i < nrb; i++)
                {
                    map.push_back(i);
                }
                HarqProcessInfoList_t none;
                TbStats_t s = LteMiErrorModel::GetTbDecodificationStats(sinr, map, size, mcs, none);
                std::printf("tb %d %u %d %.1f %.17g %.17g\n", mcs, size, nrb, snr, s.tbler, s.mi);
            }
        }
    }
    for (double snr = -12.0; snr <= 0.0; snr += 0.25)
    {
        SpectrumValue sinr(model);
        sinr = std::pow(10.0, snr / 10.0);
        std::printf("pdcch %.2f %.17g\n", snr, LteMiErrorModel::GetPcfichPdcchError(sinr));
    }
    for (int vienna = 0; vienna <= 1; vienna++)
    {
        amc->SetAttribute("AmcModel", EnumValue(vienna ? LteAmc::MiErrorModel : LteAmc::PiroEW2010));
        for (int rbg : {1, 2})
        {
            for (double base = -8.0; base <= 20.0; base += 2.0)
            {
                SpectrumValue sinr(model);
                for (int i = 0; i < 25; i++)
                {
                    sinr[i] = std::pow(10.0, (base + 0.5 * i) / 10.0);
                }
                std::vector<int> cqi = amc->CreateCqiFeedbacks(sinr, rbg);
                std::printf("cqi %s %d %.1f", vienna ? "Vienna" : "PiroEW2010", rbg, base);
                for (int c : cqi)
                {
                    std::printf(" %d", c);
                }
                std::printf("\n");
            }
        }
    }
    return 0;
}

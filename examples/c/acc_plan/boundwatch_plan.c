/* The verified monitor of acc_nominal.toml (Adaptive cruise control (paper §5.2)): its constants, written by `boundwatch export --format c`.
 * Every double is a hexadecimal constant, the runtime's bit for bit. */
#include <math.h>
#include <stddef.h>

#include "boundwatch_plan.h"

#define BW_COUNT(a) (sizeof(a) / sizeof((a)[0]))

static const bw_plan_panel_column step_map_panels[13] = {
    { { 0x1.adcbe2a800000p-24, 0x1.a9d68ecc35216p-24, 0x1.aec1e3afcc1abp-24, 0x1.a9b253a2e0bd2p-24, 0x1.a9dc9720296cep-24, 0x1.aec39b2408b20p-24, 0x0p+0, 0x0p+0 }, { 0x1.adcbe2a800000p-24, 0x1.a9d68ecc35216p-24, 0x1.aec1e3afcc1abp-24, 0x1.a9b253a2e0bd2p-24, 0x1.a9dc9720296cep-24, 0x1.aec39b2408b20p-24, 0x0p+0, 0x0p+0 } },
    { { 0x1.adfcadb280000p-24, 0x1.ae08b67000000p-24, 0x1.ae967521f3e89p-24, 0x1.a9de2c7daf73fp-24, 0x1.a9b2c98e6d124p-24, 0x1.ae983368fe6f9p-24, 0x0p+0, 0x0p+0 }, { 0x1.adfcadb280000p-24, 0x1.ae08b67000000p-24, 0x1.ae967521f3e89p-24, 0x1.a9de2c7daf73fp-24, 0x1.a9b2c98e6d124p-24, 0x1.ae983368fe6f9p-24, 0x0p+0, 0x0p+0 } },
    { { 0x1.b4f341183c000p-24, 0x1.b4966a3500000p-24, 0x1.ca11a26800000p-24, 0x1.aed90178ee8adp-24, 0x1.aea4e7f3b55a9p-24, 0x1.b4e07a727d43cp-24, 0x0p+0, 0x0p+0 }, { 0x1.b4f341183c000p-24, 0x1.b4966a3500000p-24, 0x1.ca11a26800000p-24, 0x1.aed90178ee8adp-24, 0x1.aea4e7f3b55a9p-24, 0x1.b4e07a727d43cp-24, 0x0p+0, 0x0p+0 } },
    { { 0x1.a9b252f545d9cp-24, 0x1.a9dc961ed2ea6p-24, 0x1.aec41ab291025p-24, 0x1.adca9af800000p-24, 0x1.a9e29a5a29631p-24, 0x1.aec5cfc14477fp-24, 0x0p+0, 0x0p+0 }, { 0x1.a9b252f545d9cp-24, 0x1.a9dc961ed2ea6p-24, 0x1.aec41ab291025p-24, 0x1.adca9af800000p-24, 0x1.a9e29a5a29631p-24, 0x1.aec5cfc14477fp-24, 0x0p+0, 0x0p+0 } },
    { { 0x1.a9de2c9f6f54cp-24, 0x1.a9b2c9481fe8bp-24, 0x1.ae98b3f8e7dcap-24, 0x1.adfd0e9880000p-24, 0x1.ae0f591000000p-24, 0x1.ae9a6f6e9d313p-24, 0x0p+0, 0x0p+0 }, { 0x1.a9de2c9f6f54cp-24, 0x1.a9b2c9481fe8bp-24, 0x1.ae98b3f8e7dcap-24, 0x1.adfd0e9880000p-24, 0x1.ae0f591000000p-24, 0x1.ae9a6f6e9d313p-24, 0x0p+0, 0x0p+0 } },
    { { 0x1.aed85f3d2627bp-24, 0x1.aea444adf0bd3p-24, 0x1.b4e06c5b659a7p-24, 0x1.b500f49608000p-24, 0x1.b4a40bab00000p-24, 0x1.ca2c6c6800000p-24, 0x0p+0, 0x0p+0 }, { 0x1.aed85f3d2627bp-24, 0x1.aea444adf0bd3p-24, 0x1.b4e06c5b659a7p-24, 0x1.b500f49608000p-24, 0x1.b4a40bab00000p-24, 0x1.ca2c6c6800000p-24, 0x0p+0, 0x0p+0 } },
    { { 0x1.fffffca4683abp-1, -0x1.a9d68ecc35216p-24, -0x1.aec1e3afcc1abp-24, -0x1.a9b253a2e0bd2p-24, -0x1.a9dc9720296cep-24, -0x1.aec39b2408b20p-24, 0x0p+0, 0x0p+0 }, { 0x1.fffffca4683abp-1, 0x1.a9d68ecc35216p-24, 0x1.aec1e3afcc1abp-24, 0x1.a9b253a2e0bd2p-24, 0x1.a9dc9720296cep-24, 0x1.aec39b2408b20p-24, 0x0p+0, 0x0p+0 } },
    { { 0x1.999920be2cb51p-5, 0x1.ffff54de5dc8ep-1, -0x1.ae967521f3e89p-24, -0x1.a9de2c7daf73fp-24, -0x1.a9b2c98e6d124p-24, -0x1.ae983368fe6f9p-24, 0x0p+0, 0x0p+0 }, { 0x1.999920be2cb51p-5, 0x1.ffff54de5dc8ep-1, 0x1.ae967521f3e89p-24, 0x1.a9de2c7daf73fp-24, 0x1.a9b2c98e6d124p-24, 0x1.ae983368fe6f9p-24, 0x0p+0, 0x0p+0 } },
    { { 0x1.3cff718be8327p-10, 0x1.85c8bb95665b9p-5, 0x1.cf46d6092f6edp-1, -0x1.aed90178ee8adp-24, -0x1.aea4e7f3b55a9p-24, -0x1.b4e07a727d43cp-24, 0x0p+0, 0x0p+0 }, { 0x1.3cff718be8327p-10, 0x1.85c8bb95665b9p-5, 0x1.cf46d6092f6edp-1, 0x1.aed90178ee8adp-24, 0x1.aea4e7f3b55a9p-24, 0x1.b4e07a727d43cp-24, 0x0p+0, 0x0p+0 } },
    { { -0x1.a9b252f545d9cp-24, -0x1.a9dc961ed2ea6p-24, -0x1.aec41ab291025p-24, 0x1.fffffca46aca1p-1, -0x1.a9e29a5a29631p-24, -0x1.aec5cfc14477fp-24, 0x0p+0, 0x0p+0 }, { 0x1.a9b252f545d9cp-24, 0x1.a9dc961ed2ea6p-24, 0x1.aec41ab291025p-24, 0x1.fffffca46aca1p-1, 0x1.a9e29a5a29631p-24, 0x1.aec5cfc14477fp-24, 0x0p+0, 0x0p+0 } },
    { { -0x1.a9de2c9f6f54cp-24, -0x1.a9b2c9481fe8bp-24, -0x1.ae98b3f8e7dcap-24, 0x1.999920be20985p-5, 0x1.ffff54de5083ap-1, -0x1.ae9a6f6e9d313p-24, 0x0p+0, 0x0p+0 }, { 0x1.a9de2c9f6f54cp-24, 0x1.a9b2c9481fe8bp-24, 0x1.ae98b3f8e7dcap-24, 0x1.999920be20985p-5, 0x1.ffff54de5083ap-1, 0x1.ae9a6f6e9d313p-24, 0x0p+0, 0x0p+0 } },
    { { -0x1.aed85f3d2627bp-24, -0x1.aea444adf0bd3p-24, -0x1.b4e06c5b659a7p-24, 0x1.3cff71551a3b4p-10, 0x1.85c8bb93b22cdp-5, 0x1.cf46d608f9dadp-1, 0x0p+0, 0x0p+0 }, { 0x1.aed85f3d2627bp-24, 0x1.aea444adf0bd3p-24, 0x1.b4e06c5b659a7p-24, 0x1.3cff71551a3b4p-10, 0x1.85c8bb93b22cdp-5, 0x1.cf46d608f9dadp-1, 0x0p+0, 0x0p+0 } },
    { { 0x0p+0, 0x0p+0, 0x0p+0, 0x1.54f56aebda954p-15, 0x1.3d064558ec936p-9, 0x1.85c933156a62dp-4, 0x0p+0, 0x0p+0 }, { 0x0p+0, 0x0p+0, 0x0p+0, 0x1.54f56aebda954p-15, 0x1.3d064558ec936p-9, 0x1.85c933156a62dp-4, 0x0p+0, 0x0p+0 } },
};
static const double step_map_dense[78] = {
    0x1.adcbe2a800000p-24, 0x1.adfcadb280000p-24, 0x1.b4f341183c000p-24, 0x1.a9b252f545d9cp-24,
    0x1.a9de2c9f6f54cp-24, 0x1.aed85f3d2627bp-24, 0x1.fffffca4683abp-1, 0x1.999920be2cb51p-5,
    0x1.3cff718be8327p-10, -0x1.a9b252f545d9cp-24, -0x1.a9de2c9f6f54cp-24, -0x1.aed85f3d2627bp-24,
    0x0p+0, 0x1.a9d68ecc35216p-24, 0x1.ae08b67000000p-24, 0x1.b4966a3500000p-24,
    0x1.a9dc961ed2ea6p-24, 0x1.a9b2c9481fe8bp-24, 0x1.aea444adf0bd3p-24, -0x1.a9d68ecc35216p-24,
    0x1.ffff54de5dc8ep-1, 0x1.85c8bb95665b9p-5, -0x1.a9dc961ed2ea6p-24, -0x1.a9b2c9481fe8bp-24,
    -0x1.aea444adf0bd3p-24, 0x0p+0, 0x1.aec1e3afcc1abp-24, 0x1.ae967521f3e89p-24,
    0x1.ca11a26800000p-24, 0x1.aec41ab291025p-24, 0x1.ae98b3f8e7dcap-24, 0x1.b4e06c5b659a7p-24,
    -0x1.aec1e3afcc1abp-24, -0x1.ae967521f3e89p-24, 0x1.cf46d6092f6edp-1, -0x1.aec41ab291025p-24,
    -0x1.ae98b3f8e7dcap-24, -0x1.b4e06c5b659a7p-24, 0x0p+0, 0x1.a9b253a2e0bd2p-24,
    0x1.a9de2c7daf73fp-24, 0x1.aed90178ee8adp-24, 0x1.adca9af800000p-24, 0x1.adfd0e9880000p-24,
    0x1.b500f49608000p-24, -0x1.a9b253a2e0bd2p-24, -0x1.a9de2c7daf73fp-24, -0x1.aed90178ee8adp-24,
    0x1.fffffca46aca1p-1, 0x1.999920be20985p-5, 0x1.3cff71551a3b4p-10, 0x1.54f56aebda954p-15,
    0x1.a9dc9720296cep-24, 0x1.a9b2c98e6d124p-24, 0x1.aea4e7f3b55a9p-24, 0x1.a9e29a5a29631p-24,
    0x1.ae0f591000000p-24, 0x1.b4a40bab00000p-24, -0x1.a9dc9720296cep-24, -0x1.a9b2c98e6d124p-24,
    -0x1.aea4e7f3b55a9p-24, -0x1.a9e29a5a29631p-24, 0x1.ffff54de5083ap-1, 0x1.85c8bb93b22cdp-5,
    0x1.3d064558ec936p-9, 0x1.aec39b2408b20p-24, 0x1.ae983368fe6f9p-24, 0x1.b4e07a727d43cp-24,
    0x1.aec5cfc14477fp-24, 0x1.ae9a6f6e9d313p-24, 0x1.ca2c6c6800000p-24, -0x1.aec39b2408b20p-24,
    -0x1.ae983368fe6f9p-24, -0x1.b4e07a727d43cp-24, -0x1.aec5cfc14477fp-24, -0x1.ae9a6f6e9d313p-24,
    0x1.cf46d608f9dadp-1, 0x1.85c933156a62dp-4,
};
static const double step_map_err_row[6] = {
    0x1.5ffffe1c7aa13p-49, 0x1.37ffcaa05dda5p-48, 0x1.30c622ff7fecfp-48, 0x1.5ffffe1c7c11ep-49,
    0x1.37ffcaa05a1edp-48, 0x1.30c622ff70db5p-48,
};
static const double step_map_err[78] = {
    0x1.5ffffe1c7aa13p-49, 0x1.3fffdbe96aa67p-52, 0x1.3b100a1a20b2fp-57, 0x1.24aa9908a005fp-72,
    0x1.24c8bead9c8a8p-72, 0x1.2834c17a0a3b8p-72, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x1.24c3822c64872p-72, 0x1.37ffcaa05dda5p-48, 0x1.39cebc534666fp-52,
    0x1.24c7a73531015p-72, 0x1.24aaea6195f03p-72, 0x1.2810ef3795824p-72, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x1.28254c88dc529p-72, 0x1.2807708757b02p-72,
    0x1.30c622ff7fecfp-48, 0x1.2826d25ac3b1cp-72, 0x1.2808fbbb1f67ep-72, 0x1.2c5a4a7ed5da5p-72,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x1.24aa997ffa823p-72,
    0x1.24c8be96689fep-72, 0x1.2835310323ffap-72, 0x1.5ffffe1c7c11ep-49, 0x1.3fffdbe9673e5p-52,
    0x1.3b100a0ab6c56p-57, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x1.24c7a7e61c7b1p-72, 0x1.24aaea91eafcbp-72, 0x1.28115f778cae8p-72, 0x1.24cbca1dfc745p-72,
    0x1.37ffcaa05a1edp-48, 0x1.39cebc52cbb9dp-52, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x1.28267aa8c5fa9p-72, 0x1.2808a3582eecfp-72, 0x1.2c5a542eb61edp-72,
    0x1.2827fed4df12ap-72, 0x1.280a2c9c0c120p-72, 0x1.30c622ff70db5p-48, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0,
};
static const double step_map_bias[8] = {
    -0x1.54f56aebda940p-16, -0x1.3d064558ec938p-10, -0x1.85c933156a630p-5, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
};
static const double step_map_bias_err[6] = {
    0x1.2e77bd2d9d5c0p-10, 0x1.d10007e225bb7p-8, 0x1.e9166b5911c5fp-3, 0x1.13d490d323d34p-10,
    0x1.12e0c4cbf02b4p-10, 0x1.daeb7e4c98427p-11,
};
static const double step_map_row_const[6] = {
    0x1.2e77bd2d9d5d6p-10, 0x1.d10007e225be0p-8, 0x1.e9166b5911c8ap-3, 0x1.13d490d323d48p-10,
    0x1.12e0c4cbf02c8p-10, 0x1.daeb7e4c9844ap-11,
};
static const size_t output_map_index[6] = {
    0, 1, 2, 3,
    4, 5,
};
static const double output_map_dense[36] = {
    0x1.0000000000000p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x1.0000000000000p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x1.0000000000000p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x1.0000000000000p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x1.0000000000000p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x1.0000000000000p+0,
};
static const double output_map_err_row[6] = {
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0,
};
static const double output_map_bias[8] = {
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
};
static const double output_map_row_const[6] = {
    0x1.56e1fc2f8f359p-997, 0x1.56e1fc2f8f359p-997, 0x1.56e1fc2f8f359p-997, 0x1.56e1fc2f8f359p-997,
    0x1.56e1fc2f8f359p-997, 0x1.56e1fc2f8f359p-997,
};
static const bw_plan_panel_column stage0_panels[24] = {
    { { 0x1.905bc985610ddp-6, -0x1.17218f9edffc7p-7, -0x1.a1cb687119549p-7, -0x1.27ab6737c9192p-6, 0x1.d7921dccb1ca6p-9, 0x1.81f864da967cfp-4, -0x1.01de361a5ca36p-4, -0x1.9126e6cd4759ap-4 }, { 0x1.905bc985610ddp-6, 0x1.17218f9edffc7p-7, 0x1.a1cb687119549p-7, 0x1.27ab6737c9192p-6, 0x1.d7921dccb1ca6p-9, 0x1.81f864da967cfp-4, 0x1.01de361a5ca36p-4, 0x1.9126e6cd4759ap-4 } },
    { { 0x1.7f568437ebb4ap-4, -0x1.0ac54bb9540c1p-5, -0x1.9850d704c03eap-5, -0x1.259b68710c501p-4, 0x1.0ae3e661600dbp-5, 0x1.81fc6a7aeac14p-2, -0x1.00efc1bc0bef2p-2, -0x1.90d61aa49718ap-2 }, { 0x1.7f568437ebb4ap-4, 0x1.0ac54bb9540c1p-5, 0x1.9850d704c03eap-5, 0x1.259b68710c501p-4, 0x1.0ae3e661600dbp-5, 0x1.81fc6a7aeac14p-2, 0x1.00efc1bc0bef2p-2, 0x1.90d61aa49718ap-2 } },
    { { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { -0x1.905bc985610ddp-6, 0x1.17218f9edffc7p-7, 0x1.a1cb687119549p-7, 0x1.27ab6737c9192p-6, -0x1.d7921dccb1ca6p-9, -0x1.81f864da967cfp-4, 0x1.01de361a5ca36p-4, 0x1.9126e6cd4759ap-4 }, { 0x1.905bc985610ddp-6, 0x1.17218f9edffc7p-7, 0x1.a1cb687119549p-7, 0x1.27ab6737c9192p-6, 0x1.d7921dccb1ca6p-9, 0x1.81f864da967cfp-4, 0x1.01de361a5ca36p-4, 0x1.9126e6cd4759ap-4 } },
    { { -0x1.1c09b38737688p-3, 0x1.be950f598e6d2p-3, -0x1.65d22362d15afp-4, 0x1.011b9cb36739ep-3, -0x1.0daed64a81f50p-6, -0x1.042fdb97c3ed8p-1, 0x1.858c2bb59c8f4p-2, 0x1.d4b3fbc4ad7eap-2 }, { 0x1.1c09b38737688p-3, 0x1.be950f598e6d2p-3, 0x1.65d22362d15afp-4, 0x1.011b9cb36739ep-3, 0x1.0daed64a81f50p-6, 0x1.042fdb97c3ed8p-1, 0x1.858c2bb59c8f4p-2, 0x1.d4b3fbc4ad7eap-2 } },
    { { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { 0x1.2e5476a63ef06p-8, -0x1.53de78d9ec5d7p-3, 0x1.2baaacefab6b0p-3, -0x1.22767f48eb3e5p-5, -0x1.d07da9a355dcdp-4, -0x1.a9c291e4ca870p-9, -0x1.46487881482a2p-5, 0x1.06dea945e2652p-4 }, { 0x1.2e5476a63ef06p-8, 0x1.53de78d9ec5d7p-3, 0x1.2baaacefab6b0p-3, 0x1.22767f48eb3e5p-5, 0x1.d07da9a355dcdp-4, 0x1.a9c291e4ca870p-9, 0x1.46487881482a2p-5, 0x1.06dea945e2652p-4 } },
    { { -0x1.56b2ed4e77d82p+0, 0x1.b804f444e9e37p-2, 0x1.0e12fef8ac29ep-1, -0x1.1ebfc1fa551e5p-3, -0x1.9ff601d000990p+0, -0x1.4b06bd7699c07p+0, 0x1.be94ca011c115p-2, 0x1.c8c10531775f0p+0 }, { 0x1.56b2ed4e77d82p+0, 0x1.b804f444e9e37p-2, 0x1.0e12fef8ac29ep-1, 0x1.1ebfc1fa551e5p-3, 0x1.9ff601d000990p+0, 0x1.4b06bd7699c07p+0, 0x1.be94ca011c115p-2, 0x1.c8c10531775f0p+0 } },
    { { 0x1.5e2d447179ef1p-5, 0x1.5b1286089b8f6p-7, -0x1.d62559a357a09p-5, 0x1.8e1ed9494dc87p-4, -0x1.a478ea4983bcfp-6, -0x1.379f77c91d5e5p-9, 0x1.d089e6a139ceep-7, 0x1.05f5a97760703p-5 }, { 0x1.5e2d447179ef1p-5, 0x1.5b1286089b8f6p-7, 0x1.d62559a357a09p-5, 0x1.8e1ed9494dc87p-4, 0x1.a478ea4983bcfp-6, 0x1.379f77c91d5e5p-9, 0x1.d089e6a139ceep-7, 0x1.05f5a97760703p-5 } },
    { { 0x1.56b23c0606eb6p-3, 0x1.5b5407977dc6fp-5, -0x1.d27b0362a1815p-3, 0x1.8d19473d8ad09p-2, -0x1.a04c642675162p-4, -0x1.cc66e9ec56c45p-8, 0x1.d081c6bf6bcb2p-5, 0x1.f696d5d2c2ed8p-4 }, { 0x1.56b23c0606eb6p-3, 0x1.5b5407977dc6fp-5, 0x1.d27b0362a1815p-3, 0x1.8d19473d8ad09p-2, 0x1.a04c642675162p-4, 0x1.cc66e9ec56c45p-8, 0x1.d081c6bf6bcb2p-5, 0x1.f696d5d2c2ed8p-4 } },
    { { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { -0x1.5e2d447179ef1p-5, -0x1.5b1286089b8f6p-7, 0x1.d62559a357a09p-5, -0x1.8e1ed9494dc87p-4, 0x1.a478ea4983bcfp-6, 0x1.379f77c91d5e5p-9, -0x1.d089e6a139ceep-7, -0x1.05f5a97760703p-5 }, { 0x1.5e2d447179ef1p-5, 0x1.5b1286089b8f6p-7, 0x1.d62559a357a09p-5, 0x1.8e1ed9494dc87p-4, 0x1.a478ea4983bcfp-6, 0x1.379f77c91d5e5p-9, 0x1.d089e6a139ceep-7, 0x1.05f5a97760703p-5 } },
    { { -0x1.3171d4d2bcfa8p-2, 0x1.2645764127700p-12, 0x1.5af00254fbc30p-3, -0x1.b864aa68e89fap-2, -0x1.5be53e5b9ea6cp-5, 0x1.8a0225e1662d1p-7, -0x1.66e01288a4cc6p-3, -0x1.17c51aa3d6162p-3 }, { 0x1.3171d4d2bcfa8p-2, 0x1.2645764127700p-12, 0x1.5af00254fbc30p-3, 0x1.b864aa68e89fap-2, 0x1.5be53e5b9ea6cp-5, 0x1.8a0225e1662d1p-7, 0x1.66e01288a4cc6p-3, 0x1.17c51aa3d6162p-3 } },
    { { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { 0x1.20c701d8c4ceap-4, -0x1.fbeaf58f878dbp-5, 0x1.27ef5fd853d71p-3, -0x1.5abb28fd5d6e5p-4, 0x1.4b20dcf0ebc3ap-3, -0x1.98ad8d2f60865p-3, 0x1.93fb53f97d8b6p-4, -0x1.e11d25176a718p-7 }, { 0x1.20c701d8c4ceap-4, 0x1.fbeaf58f878dbp-5, 0x1.27ef5fd853d71p-3, 0x1.5abb28fd5d6e5p-4, 0x1.4b20dcf0ebc3ap-3, 0x1.98ad8d2f60865p-3, 0x1.93fb53f97d8b6p-4, 0x1.e11d25176a718p-7 } },
    { { -0x1.62ec6726efc4fp+0, 0x1.c249657c0b02ap-3, 0x1.3f754387f431dp+0, -0x1.4174f66b7baf4p+1, 0x1.71b649f7d1ce1p-1, 0x1.c3fdeb579d8afp+2, -0x1.d4173a254698fp-3, 0x1.4bf82516b6ae8p-1 }, { 0x1.62ec6726efc4fp+0, 0x1.c249657c0b02ap-3, 0x1.3f754387f431dp+0, 0x1.4174f66b7baf4p+1, 0x1.71b649f7d1ce1p-1, 0x1.c3fdeb579d8afp+2, 0x1.d4173a254698fp-3, 0x1.4bf82516b6ae8p-1 } },
    { { 0x1.caaa3684dbbc2p-9, -0x1.0d07bfc795dc7p-4, 0x1.8e70bfa62d91fp-8, -0x1.65449d6cc24e5p-8, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x1.caaa3684dbbc2p-9, 0x1.0d07bfc795dc7p-4, 0x1.8e70bfa62d91fp-8, 0x1.65449d6cc24e5p-8, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { 0x1.0210518933af6p-5, -0x1.0982c3a008c9ap-2, 0x1.7566de7c33275p-6, 0x1.180f8e32eb2bfp-9, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x1.0210518933af6p-5, 0x1.0982c3a008c9ap-2, 0x1.7566de7c33275p-6, 0x1.180f8e32eb2bfp-9, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { -0x1.caaa3684dbbc2p-9, 0x1.0d07bfc795dc7p-4, -0x1.8e70bfa62d91fp-8, 0x1.65449d6cc24e5p-8, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x1.caaa3684dbbc2p-9, 0x1.0d07bfc795dc7p-4, 0x1.8e70bfa62d91fp-8, 0x1.65449d6cc24e5p-8, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { -0x1.5a8e09d58ad41p-5, 0x1.602620e93cf06p-3, 0x1.7ccccb605cdebp-3, 0x1.7acccff41c6c5p-7, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x1.5a8e09d58ad41p-5, 0x1.602620e93cf06p-3, 0x1.7ccccb605cdebp-3, 0x1.7acccff41c6c5p-7, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { -0x1.641fbd6d9153ep-5, 0x1.7c23866d9b27fp-3, -0x1.c3a093068ed0ep-3, -0x1.3729af213b4eep-4, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x1.641fbd6d9153ep-5, 0x1.7c23866d9b27fp-3, 0x1.c3a093068ed0ep-3, 0x1.3729af213b4eep-4, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
    { { 0x1.e23e467efe1fbp-1, 0x1.d19a2b627e21bp+0, -0x1.400fc8bdbd8f7p-2, -0x1.127fa6f07214cp+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 }, { 0x1.e23e467efe1fbp-1, 0x1.d19a2b627e21bp+0, 0x1.400fc8bdbd8f7p-2, 0x1.127fa6f07214cp+0, 0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0 } },
};
static const double stage0_dense[160] = {
    0x1.905bc985610ddp-6, 0x1.7f568437ebb4ap-4, 0x0p+0, -0x1.905bc985610ddp-6,
    -0x1.1c09b38737688p-3, 0x0p+0, 0x1.2e5476a63ef06p-8, -0x1.56b2ed4e77d82p+0,
    -0x1.17218f9edffc7p-7, -0x1.0ac54bb9540c1p-5, 0x0p+0, 0x1.17218f9edffc7p-7,
    0x1.be950f598e6d2p-3, 0x0p+0, -0x1.53de78d9ec5d7p-3, 0x1.b804f444e9e37p-2,
    -0x1.a1cb687119549p-7, -0x1.9850d704c03eap-5, 0x0p+0, 0x1.a1cb687119549p-7,
    -0x1.65d22362d15afp-4, 0x0p+0, 0x1.2baaacefab6b0p-3, 0x1.0e12fef8ac29ep-1,
    -0x1.27ab6737c9192p-6, -0x1.259b68710c501p-4, 0x0p+0, 0x1.27ab6737c9192p-6,
    0x1.011b9cb36739ep-3, 0x0p+0, -0x1.22767f48eb3e5p-5, -0x1.1ebfc1fa551e5p-3,
    0x1.d7921dccb1ca6p-9, 0x1.0ae3e661600dbp-5, 0x0p+0, -0x1.d7921dccb1ca6p-9,
    -0x1.0daed64a81f50p-6, 0x0p+0, -0x1.d07da9a355dcdp-4, -0x1.9ff601d000990p+0,
    0x1.81f864da967cfp-4, 0x1.81fc6a7aeac14p-2, 0x0p+0, -0x1.81f864da967cfp-4,
    -0x1.042fdb97c3ed8p-1, 0x0p+0, -0x1.a9c291e4ca870p-9, -0x1.4b06bd7699c07p+0,
    -0x1.01de361a5ca36p-4, -0x1.00efc1bc0bef2p-2, 0x0p+0, 0x1.01de361a5ca36p-4,
    0x1.858c2bb59c8f4p-2, 0x0p+0, -0x1.46487881482a2p-5, 0x1.be94ca011c115p-2,
    -0x1.9126e6cd4759ap-4, -0x1.90d61aa49718ap-2, 0x0p+0, 0x1.9126e6cd4759ap-4,
    0x1.d4b3fbc4ad7eap-2, 0x0p+0, 0x1.06dea945e2652p-4, 0x1.c8c10531775f0p+0,
    0x1.5e2d447179ef1p-5, 0x1.56b23c0606eb6p-3, 0x0p+0, -0x1.5e2d447179ef1p-5,
    -0x1.3171d4d2bcfa8p-2, 0x0p+0, 0x1.20c701d8c4ceap-4, -0x1.62ec6726efc4fp+0,
    0x1.5b1286089b8f6p-7, 0x1.5b5407977dc6fp-5, 0x0p+0, -0x1.5b1286089b8f6p-7,
    0x1.2645764127700p-12, 0x0p+0, -0x1.fbeaf58f878dbp-5, 0x1.c249657c0b02ap-3,
    -0x1.d62559a357a09p-5, -0x1.d27b0362a1815p-3, 0x0p+0, 0x1.d62559a357a09p-5,
    0x1.5af00254fbc30p-3, 0x0p+0, 0x1.27ef5fd853d71p-3, 0x1.3f754387f431dp+0,
    0x1.8e1ed9494dc87p-4, 0x1.8d19473d8ad09p-2, 0x0p+0, -0x1.8e1ed9494dc87p-4,
    -0x1.b864aa68e89fap-2, 0x0p+0, -0x1.5abb28fd5d6e5p-4, -0x1.4174f66b7baf4p+1,
    -0x1.a478ea4983bcfp-6, -0x1.a04c642675162p-4, 0x0p+0, 0x1.a478ea4983bcfp-6,
    -0x1.5be53e5b9ea6cp-5, 0x0p+0, 0x1.4b20dcf0ebc3ap-3, 0x1.71b649f7d1ce1p-1,
    -0x1.379f77c91d5e5p-9, -0x1.cc66e9ec56c45p-8, 0x0p+0, 0x1.379f77c91d5e5p-9,
    0x1.8a0225e1662d1p-7, 0x0p+0, -0x1.98ad8d2f60865p-3, 0x1.c3fdeb579d8afp+2,
    0x1.d089e6a139ceep-7, 0x1.d081c6bf6bcb2p-5, 0x0p+0, -0x1.d089e6a139ceep-7,
    -0x1.66e01288a4cc6p-3, 0x0p+0, 0x1.93fb53f97d8b6p-4, -0x1.d4173a254698fp-3,
    0x1.05f5a97760703p-5, 0x1.f696d5d2c2ed8p-4, 0x0p+0, -0x1.05f5a97760703p-5,
    -0x1.17c51aa3d6162p-3, 0x0p+0, -0x1.e11d25176a718p-7, 0x1.4bf82516b6ae8p-1,
    0x1.caaa3684dbbc2p-9, 0x1.0210518933af6p-5, 0x0p+0, -0x1.caaa3684dbbc2p-9,
    -0x1.5a8e09d58ad41p-5, 0x0p+0, -0x1.641fbd6d9153ep-5, 0x1.e23e467efe1fbp-1,
    -0x1.0d07bfc795dc7p-4, -0x1.0982c3a008c9ap-2, 0x0p+0, 0x1.0d07bfc795dc7p-4,
    0x1.602620e93cf06p-3, 0x0p+0, 0x1.7c23866d9b27fp-3, 0x1.d19a2b627e21bp+0,
    0x1.8e70bfa62d91fp-8, 0x1.7566de7c33275p-6, 0x0p+0, -0x1.8e70bfa62d91fp-8,
    0x1.7ccccb605cdebp-3, 0x0p+0, -0x1.c3a093068ed0ep-3, -0x1.400fc8bdbd8f7p-2,
    -0x1.65449d6cc24e5p-8, 0x1.180f8e32eb2bfp-9, 0x0p+0, 0x1.65449d6cc24e5p-8,
    0x1.7acccff41c6c5p-7, 0x0p+0, -0x1.3729af213b4eep-4, -0x1.127fa6f07214cp+0,
};
static const double stage0_err_row[20] = {
    0x1.81894af846d33p-49, 0x1.ef0592cd871ffp-51, 0x1.2fd55ed7c1af3p-50, 0x1.4297ba399fc23p-52,
    0x1.d3f4c20a00ac3p-49, 0x1.746795256cf89p-49, 0x1.f66763413f939p-51, 0x1.00ec92ebd3258p-48,
    0x1.8f49f40bcdbdap-49, 0x1.fa92922b8c630p-52, 0x1.6763ebf8f2b82p-49, 0x1.69a39538eb253p-48,
    0x1.9fed1336cc07ep-50, 0x1.fc7da8c2913c6p-47, 0x1.074d10b4f7b61p-51, 0x1.757729b98d846p-50,
    0x1.0f4307a76ef1ep-49, 0x1.05e6b86766f30p-48, 0x1.6811c1d575417p-51, 0x1.34cf9bce80577p-49,
};
static const double stage0_err[160] = {
    0x1.c26742b60d2fap-55, 0x1.af4154bee92b4p-53, 0x1.56e1fc2f8f35ap-997, 0x1.c26742b60d2fap-55,
    0x1.3f8ae9f81e55ap-52, 0x1.56e1fc2f8f35ap-997, 0x1.541f057b06ce8p-57, 0x1.81894af846d33p-49,
    0x1.3a05c192bbfc1p-56, 0x1.2c1df5307e8dap-54, 0x1.56e1fc2f8f35ap-997, 0x1.3a05c192bbfc1p-56,
    0x1.f667b144c03adp-52, 0x1.56e1fc2f8f35ap-997, 0x1.7e5a47f529e93p-52, 0x1.ef0592cd871ffp-51,
    0x1.d604d57f3c7f3p-56, 0x1.cb5af1e558468p-54, 0x1.56e1fc2f8f35ap-997, 0x1.d604d57f3c7f3p-56,
    0x1.aef3acda41e67p-52, 0x1.56e1fc2f8f35ap-997, 0x1.5120028da0d87p-52, 0x1.2fd55ed7c1af3p-50,
    0x1.4ca0d41ec23c5p-55, 0x1.4a4ed57f2dda2p-53, 0x1.56e1fc2f8f35ap-997, 0x1.4ca0d41ec23c5p-55,
    0x1.213f1049d4213p-52, 0x1.56e1fc2f8f35ap-997, 0x1.46c54f3208a63p-54, 0x1.4297ba399fc23p-52,
    0x1.094230c32401ep-57, 0x1.2c40632d8c0f7p-54, 0x1.56e1fc2f8f35ap-997, 0x1.094230c32401ep-57,
    0x1.c0ce6dd12f051p-54, 0x1.56e1fc2f8f35ap-997, 0x1.0546af6be04c4p-52, 0x1.d3f4c20a00ac3p-49,
    0x1.b2377175e94cap-53, 0x1.b23bf7ca48197p-51, 0x1.56e1fc2f8f35ap-997, 0x1.b2377175e94cap-53,
    0x1.24b5d70abc6b4p-50, 0x1.56e1fc2f8f35ap-997, 0x1.defae42163d7fp-58, 0x1.746795256cf89p-49,
    0x1.2219fcdda837ep-53, 0x1.210db9f38d6d1p-51, 0x1.56e1fc2f8f35ap-997, 0x1.2219fcdda837ep-53,
    0x1.b63db12c50213p-51, 0x1.56e1fc2f8f35ap-997, 0x1.6f118791712f7p-54, 0x1.f66763413f939p-51,
    0x1.c34bc3a6f044ep-53, 0x1.c2f0ddf929fbcp-51, 0x1.56e1fc2f8f35ap-997, 0x1.c34bc3a6f044ep-53,
    0x1.07a53d9ea1975p-50, 0x1.56e1fc2f8f35ap-997, 0x1.27ba7e6e9eb1dp-53, 0x1.00ec92ebd3258p-48,
    0x1.89f2ecffa92d0p-54, 0x1.81888386c7c8ep-52, 0x1.56e1fc2f8f35ap-997, 0x1.89f2ecffa92d0p-54,
    0x1.57a00f6d1499ep-51, 0x1.56e1fc2f8f35ap-997, 0x1.44dfe213dd688p-53, 0x1.8f49f40bcdbdap-49,
    0x1.8674d6c9af016p-56, 0x1.86be888a6d7fep-54, 0x1.56e1fc2f8f35ap-997, 0x1.8674d6c9af016p-56,
    0x1.880996af76cc4p-53, 0x1.56e1fc2f8f35ap-997, 0x1.1db42a20bc3fcp-53, 0x1.fa92922b8c630p-52,
    0x1.0875026be14a6p-53, 0x1.066531e77ad8dp-51, 0x1.56e1fc2f8f35ap-997, 0x1.0875026be14a6p-53,
    0x1.49a3627f2813ep-51, 0x1.56e1fc2f8f35ap-997, 0x1.4ced4bd35e520p-52, 0x1.6763ebf8f2b82p-49,
    0x1.bfe2b47277819p-53, 0x1.bebc70253c2abp-51, 0x1.56e1fc2f8f35ap-997, 0x1.bfe2b47277819p-53,
    0x1.ef713fb605b3ap-51, 0x1.56e1fc2f8f35ap-997, 0x1.86128e1d091c3p-53, 0x1.69a39538eb253p-48,
    0x1.d9080792b434ap-55, 0x1.d455f0ab43b8fp-53, 0x1.56e1fc2f8f35ap-997, 0x1.d9080792b434ap-55,
    0x1.1b17351a842bfp-51, 0x1.56e1fc2f8f35ap-997, 0x1.7484f88f093c2p-52, 0x1.9fed1336cc07ep-50,
    0x1.5e9366c2410a3p-58, 0x1.02f9e394f0ce8p-56, 0x1.56e1fc2f8f35ap-997, 0x1.5e9366c2410a3p-58,
    0x1.bb426a9d92f2cp-56, 0x1.56e1fc2f8f35ap-997, 0x1.cbc33ed54c973p-52, 0x1.fc7da8c2913c6p-47,
    0x1.054d91bab0847p-55, 0x1.0548ffcbaca25p-53, 0x1.56e1fc2f8f35ap-997, 0x1.054d91bab0847p-55,
    0x1.93bc14d9b9660p-52, 0x1.56e1fc2f8f35ap-997, 0x1.c67abe78ad3cep-53, 0x1.074d10b4f7b61p-51,
    0x1.26b45ea64c7e4p-54, 0x1.1ab4d8468da5bp-52, 0x1.56e1fc2f8f35ap-997, 0x1.26b45ea64c7e4p-54,
    0x1.3abdbdf850d8fp-52, 0x1.56e1fc2f8f35ap-997, 0x1.0ea064dd2bdffp-55, 0x1.757729b98d846p-50,
    0x1.01ffbeaabb99ep-57, 0x1.22525bba5a256p-54, 0x1.56e1fc2f8f35ap-997, 0x1.01ffbeaabb99ep-57,
    0x1.85dfcb103c2eap-54, 0x1.56e1fc2f8f35ap-997, 0x1.90a3b51b437e7p-54, 0x1.0f4307a76ef1ep-49,
    0x1.2ea8b7c088981p-53, 0x1.2ab31c1409e2ep-51, 0x1.56e1fc2f8f35ap-997, 0x1.2ea8b7c088981p-53,
    0x1.8f50c5a4e17e8p-51, 0x1.56e1fc2f8f35ap-997, 0x1.aba7f73b4e8d0p-52, 0x1.05e6b86766f30p-48,
    0x1.c03ed79af3444p-57, 0x1.a413ba4bb98c5p-55, 0x1.56e1fc2f8f35ap-997, 0x1.c03ed79af3444p-57,
    0x1.0ab5a9afab6eep-51, 0x1.56e1fc2f8f35ap-997, 0x1.fc14a56760ab1p-52, 0x1.6811c1d575417p-51,
    0x1.91ed311a5a983p-57, 0x1.3b117ff948918p-58, 0x1.56e1fc2f8f35ap-997, 0x1.91ed311a5a983p-57,
    0x1.23d794f7a2215p-55, 0x1.56e1fc2f8f35ap-997, 0x1.5e0ee50562b8dp-53, 0x1.34cf9bce80577p-49,
};
static const double stage0_bias[24] = {
    0x1.b63ff933cb2b9p+0, -0x1.0897eca3116d2p-2, -0x1.301b8dcfe5c24p-1, 0x1.64290dad5a748p+0,
    0x1.651347f5f2521p+2, 0x1.e568ee03ae120p-1, -0x1.00e2909347334p-1, -0x1.1109f225d6568p+0,
    0x1.04f6f49945a7cp+0, -0x1.6dc1fb7e7e078p+0, -0x1.49e3bc5228ec6p+0, 0x1.43ddecbec18d6p+1,
    0x1.422af41979020p-2, -0x1.490da8a6390d6p+1, 0x1.6863c4ebf1b6fp-1, -0x1.76d95b2f5f13cp-1,
    -0x1.99b9eb15bb4efp+0, -0x1.3d6a8a2e9bb9ep+1, 0x1.ad07f5d265366p-3, 0x1.38a2a68e31202p+2,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
};
static const double stage0_bias_err[20] = {
    0x1.b63ff933cb2bbp-52, 0x1.0897eca3116d4p-54, 0x1.301b8dcfe5c26p-53, 0x1.64290dad5a74ap-52,
    0x1.651347f5f2523p-50, 0x1.e568ee03ae122p-53, 0x1.00e2909347336p-53, 0x1.1109f225d656ap-52,
    0x1.04f6f49945a7ep-52, 0x1.6dc1fb7e7e07ap-52, 0x1.49e3bc5228ec8p-52, 0x1.43ddecbec18d8p-51,
    0x1.422af41979022p-54, 0x1.490da8a6390d8p-51, 0x1.6863c4ebf1b71p-53, 0x1.76d95b2f5f13ep-53,
    0x1.99b9eb15bb4f1p-52, 0x1.3d6a8a2e9bba0p-51, 0x1.ad07f5d265368p-55, 0x1.38a2a68e31204p-50,
};
static const double stage0_row_const[20] = {
    0x1.9adbf9a08e7a4p-48, 0x1.f01cdbb1c0ae5p-51, 0x1.1d19d4f2e7672p-49, 0x1.4de67cd284ce6p-48,
    0x1.4ec21376932e1p-46, 0x1.c7125f2373327p-49, 0x1.e1a8cf142581cp-50, 0x1.fff2a606f1e3fp-49,
    0x1.e94f0a9f629c4p-49, 0x1.56e5dbc696284p-48, 0x1.3545808d065ebp-48, 0x1.2fa00df2d5759p-47,
    0x1.2e0844d7e172fp-50, 0x1.347cce1bd57d9p-47, 0x1.51dd889d329cap-49, 0x1.5f6bc57c6923bp-49,
    0x1.801e4c645f9b5p-48, 0x1.2993e18bb1ff4p-47, 0x1.923776753ee46p-51, 0x1.25187c254e0f2p-46,
};
static const double stage1_pairs[40] = {
    -0x1.a4b4e027cce24p-1, 0x1.a4b4e027cce24p-1, -0x1.2c1c63bde43d9p+0, 0x1.2c1c63bde43d9p+0,
    -0x1.7a113e52550a5p+0, 0x1.7a113e52550a5p+0, -0x1.54400e821f75fp-1, 0x1.54400e821f75fp-1,
    0x1.f4db2226fddfcp-3, 0x1.f4db2226fddfcp-3, 0x1.2cc9921cf24e5p+1, 0x1.2cc9921cf24e5p+1,
    0x1.405a5bddee794p+0, 0x1.405a5bddee794p+0, 0x1.e8f00682827f9p+0, 0x1.e8f00682827f9p+0,
    0x1.14863b19f033ep+0, 0x1.14863b19f033ep+0, -0x1.5b6dae03fe5d0p-1, 0x1.5b6dae03fe5d0p-1,
    0x1.2cfc57a7df032p+0, 0x1.2cfc57a7df032p+0, 0x1.8a6142a1aa520p+0, 0x1.8a6142a1aa520p+0,
    0x1.a40c09726004dp-1, 0x1.a40c09726004dp-1, -0x1.611574fd929bep-7, 0x1.611574fd929bep-7,
    -0x1.99e81841beadap+0, 0x1.99e81841beadap+0, 0x1.2ddb38d89d2b5p-1, 0x1.2ddb38d89d2b5p-1,
    0x1.e8712a943f3cfp-3, 0x1.e8712a943f3cfp-3, -0x1.0085467fd58b0p+0, 0x1.0085467fd58b0p+0,
    -0x1.5e5fe0399eb68p+0, 0x1.5e5fe0399eb68p+0, -0x1.4e5f5a248d149p-2, 0x1.4e5f5a248d149p-2,
};
static const double stage1_dense[20] = {
    -0x1.a4b4e027cce24p-1, -0x1.2c1c63bde43d9p+0, -0x1.7a113e52550a5p+0, -0x1.54400e821f75fp-1,
    0x1.f4db2226fddfcp-3, 0x1.2cc9921cf24e5p+1, 0x1.405a5bddee794p+0, 0x1.e8f00682827f9p+0,
    0x1.14863b19f033ep+0, -0x1.5b6dae03fe5d0p-1, 0x1.2cfc57a7df032p+0, 0x1.8a6142a1aa520p+0,
    0x1.a40c09726004dp-1, -0x1.611574fd929bep-7, -0x1.99e81841beadap+0, 0x1.2ddb38d89d2b5p-1,
    0x1.e8712a943f3cfp-3, -0x1.0085467fd58b0p+0, -0x1.5e5fe0399eb68p+0, -0x1.4e5f5a248d149p-2,
};
static const double stage1_err_row[1] = {
    0x0p+0,
};
static const double stage1_bias[8] = {
    -0x1.5c793be5af3afp-1, 0x0p+0, 0x0p+0, 0x0p+0,
    0x0p+0, 0x0p+0, 0x0p+0, 0x0p+0,
};
static const double stage1_row_const[1] = {
    0x1.1b2280aa9e61bp-48,
};
static const bw_plan_stage network[2] = {
    {
    {
        20, 8,
        NULL, 0,
        stage0_panels, BW_COUNT(stage0_panels),
        BW_PLAN_LAYOUT_PANELS, 0,
        NULL, 0,
        NULL, 0,
        stage0_dense, BW_COUNT(stage0_dense),
        stage0_err_row, BW_COUNT(stage0_err_row), 0,
        stage0_err, BW_COUNT(stage0_err),
        stage0_bias, BW_COUNT(stage0_bias),
        stage0_bias_err, BW_COUNT(stage0_bias_err),
        0x1.c000000000000p-49, 1, 1,
        stage0_row_const, BW_COUNT(stage0_row_const),
        0x1.d2495a6c76a0ap+2, 0x1.4ec21376932d7p-46, 0x1.064942dd02ba6p-46,
    },
    BW_PLAN_TANH, 0x0p+0, 0x0p+0,
},
    {
    {
        1, 20,
        stage1_pairs, BW_COUNT(stage1_pairs) / 2,
        NULL, 0,
        BW_PLAN_LAYOUT_ROWS, 0,
        NULL, 0,
        NULL, 0,
        stage1_dense, BW_COUNT(stage1_dense),
        stage1_err_row, BW_COUNT(stage1_err_row), 0,
        NULL, 0,
        stage1_bias, BW_COUNT(stage1_bias),
        NULL, 0,
        0x1.a000000000000p-48, 0, 1,
        stage1_row_const, BW_COUNT(stage1_row_const),
        0x1.452e4b7903575p+4, 0x1.1b2280aa9e605p-48, 0x0p+0,
    },
    BW_PLAN_CLIP, -0x1.8000000000000p+1, 0x1.0000000000000p+1,
},
};
static const bw_plan_direct_row direct_rows[6] = {
    { 0, 0, 0x1.0000000000000p+0 }, { 1, 1, 0x1.0000000000000p+0 }, { 2, 2, 0x1.0000000000000p+0 }, { 3, 3, 0x1.0000000000000p+0 },
    { 4, 4, 0x1.0000000000000p+0 }, { 5, 5, 0x1.0000000000000p+0 },
};
static const double constraint0_c[6] = {
    0x1.0000000000000p+0, 0x0p+0, 0x0p+0, -0x1.0000000000000p+0,
    0x0p+0, 0x0p+0,
};
static const bw_plan_constraint constraints[2] = {
    { BW_PLAN_CONSTRAINT_LINEAR, 0, 0x0p+0, 0x0p+0, constraint0_c, BW_COUNT(constraint0_c), 0x1.4000000000000p+2 },
    { BW_PLAN_CONSTRAINT_STATE, 4, 0x0p+0, 0x1.1800000000000p+5, NULL, 0, 0x0p+0 },
};
static const double x0_lower[6] = {
    0x1.8800000000000p+5, 0x1.3000000000000p+4, -0x1.0000000000000p+0, 0x1.2000000000000p+3,
    0x1.3000000000000p+4, -0x1.0000000000000p+0,
};
static const double x0_upper[6] = {
    0x1.9800000000000p+5, 0x1.5000000000000p+4, 0x1.0000000000000p+0, 0x1.6000000000000p+3,
    0x1.5000000000000p+4, 0x1.0000000000000p+0,
};
static const double u_lower[2] = {
    0x1.e000000000000p+4, 0x1.6666666666666p+0,
};
static const double u_upper[2] = {
    0x1.e000000000000p+4, 0x1.6666666666666p+0,
};
static const double v_lower[6] = {
    -0x1.0624dd2f1a9fcp-10, -0x1.0624dd2f1a9fcp-10, -0x1.0624dd2f1a9fcp-10, -0x1.0624dd2f1a9fcp-10,
    -0x1.0624dd2f1a9fcp-10, -0x1.0624dd2f1a9fcp-10,
};
static const double v_upper[6] = {
    0x1.0624dd2f1a9fcp-10, 0x1.0624dd2f1a9fcp-10, 0x1.0624dd2f1a9fcp-10, 0x1.0624dd2f1a9fcp-10,
    0x1.0624dd2f1a9fcp-10, 0x1.0624dd2f1a9fcp-10,
};

const bw_plan boundwatch_plan = {
    BW_PLAN_ABI,
    6, 6, 2,
    x0_lower, BW_COUNT(x0_lower),
    x0_upper, BW_COUNT(x0_upper),
    u_lower, BW_COUNT(u_lower),
    u_upper, BW_COUNT(u_upper),
    v_lower, BW_COUNT(v_lower),
    v_upper, BW_COUNT(v_upper),
    {
        6, 13,
        NULL, 0,
        step_map_panels, BW_COUNT(step_map_panels),
        BW_PLAN_LAYOUT_PANELS, 0,
        NULL, 0,
        NULL, 0,
        step_map_dense, BW_COUNT(step_map_dense),
        step_map_err_row, BW_COUNT(step_map_err_row), 0,
        step_map_err, BW_COUNT(step_map_err),
        step_map_bias, BW_COUNT(step_map_bias),
        step_map_bias_err, BW_COUNT(step_map_bias_err),
        0x1.3000000000000p-48, 1, 1,
        step_map_row_const, BW_COUNT(step_map_row_const),
        0x1.0d1ec034ed2a8p+0, 0x1.e9166b5911c71p-3, 0x1.4b9cbafbd9451p-48,
    },
    {
        6, 6,
        NULL, 0,
        NULL, 0,
        BW_PLAN_LAYOUT_SELECT, 1,
        NULL, 0,
        output_map_index, BW_COUNT(output_map_index),
        output_map_dense, BW_COUNT(output_map_dense),
        output_map_err_row, BW_COUNT(output_map_err_row), 0,
        NULL, 0,
        output_map_bias, BW_COUNT(output_map_bias),
        NULL, 0,
        0x1.8000000000000p-49, 0, 0,
        output_map_row_const, BW_COUNT(output_map_row_const),
        0x1.000000000000ap+0, 0x0p+0, 0x0p+0,
    },
    BW_PLAN_READS_MEASUREMENT,
    network, BW_COUNT(network),
    0,
    direct_rows, BW_COUNT(direct_rows),
    constraints, BW_COUNT(constraints),
};

const char *const boundwatch_plan_constraint_names[BOUNDWATCH_PLAN_CONSTRAINTS] = { "gap", "ego speed" };
const char *const boundwatch_plan_output_names[BOUNDWATCH_PLAN_OUTPUTS] = { "p_l", "v_l", "a_l", "p_e", "v_e", "a_e" };

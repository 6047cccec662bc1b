#ifndef OPENMM_MPC_PHILOX_H_
#define OPENMM_MPC_PHILOX_H_

// Philox4x32-10 (Salmon et al., SC'11), the same bijection and counter layout as
// openmm_mpc/philox.py: counter = (index, step, purpose, domain), key = (seed & 0xffffffff, seed >> 32),
// uniforms u = (u32 + 0.5) * 2^-32.

#include <cmath>
#include <cstdint>

namespace OpenMMMPC {

const uint32_t DOMAIN_COLLISION = 1;
const uint32_t DOMAIN_GRID_SHIFT = 2;
const uint32_t DOMAIN_IDENTITY_WALK = 3;
const uint32_t DOMAIN_THERMOSTAT_PASS = 4; ///< thermostat passes between collisions
const uint32_t GLOBAL_INDEX = 0xFFFFFFFFu;

inline void philox4x32_10(const uint32_t counter[4], uint64_t seed, uint32_t out[4]) {
    uint32_t c0 = counter[0], c1 = counter[1], c2 = counter[2], c3 = counter[3];
    uint32_t k0 = (uint32_t) (seed & 0xFFFFFFFFu), k1 = (uint32_t) (seed >> 32);
    for (int round = 0; round < 10; round++) {
        if (round) {
            k0 += 0x9E3779B9u;
            k1 += 0xBB67AE85u;
        }
        uint64_t p0 = (uint64_t) 0xD2511F53u * c0;
        uint64_t p1 = (uint64_t) 0xCD9E8D57u * c2;
        uint32_t n0 = (uint32_t) (p1 >> 32) ^ c1 ^ k0;
        uint32_t n1 = (uint32_t) p1;
        uint32_t n2 = (uint32_t) (p0 >> 32) ^ c3 ^ k1;
        uint32_t n3 = (uint32_t) p0;
        c0 = n0; c1 = n1; c2 = n2; c3 = n3;
    }
    out[0] = c0; out[1] = c1; out[2] = c2; out[3] = c3;
}

/** Four uniforms in (0, 1) from counter (index, step, purpose, domain), exactly as philox.uniforms. */
inline void philoxUniforms(uint64_t seed, uint32_t index, uint32_t step, uint32_t purpose, uint32_t domain, double u[4]) {
    const uint32_t counter[4] = {index, step, purpose, domain};
    uint32_t words[4];
    philox4x32_10(counter, seed, words);
    const double twoPowMinus32 = 1.0 / 4294967296.0;
    for (int i = 0; i < 4; i++)
        u[i] = ((double) words[i] + 0.5) * twoPowMinus32;
}

} // namespace OpenMMMPC

#endif

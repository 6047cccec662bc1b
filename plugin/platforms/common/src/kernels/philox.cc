/**
 * Philox4x32-10 on the device: the bijection, counter layout and uniforms of
 * platforms/cpu/src/Philox.h (and openmm_mpc/physics/philox.py), so that a device collision draws
 * exactly the numbers the CPU collider draws. Counter (index, step, purpose, domain), key (k0, k1)
 * = (seed & 0xffffffff, seed >> 32). Needs region.cc before it (creal).
 */

typedef struct {
    creal u[4];
} MPCUniforms;

DEVICE MPCUniforms philoxUniforms(unsigned int k0, unsigned int k1, unsigned int index, unsigned int step,
                                  unsigned int purpose, unsigned int domain) {
    unsigned int c0 = index, c1 = step, c2 = purpose, c3 = domain;
    for (int round = 0; round < 10; round++) {
        if (round > 0) {
            k0 += 0x9E3779B9u;
            k1 += 0xBB67AE85u;
        }
        // 32 x 32 -> 64-bit products as the CPU's uint64_t arithmetic (mm_ulong exists on every platform)
        mm_ulong p0 = ((mm_ulong) 0xD2511F53u) * c0;
        mm_ulong p1 = ((mm_ulong) 0xCD9E8D57u) * c2;
        unsigned int n0 = ((unsigned int) (p1 >> 32)) ^ c1 ^ k0;
        unsigned int n1 = (unsigned int) p1;
        unsigned int n2 = ((unsigned int) (p0 >> 32)) ^ c3 ^ k1;
        unsigned int n3 = (unsigned int) p0;
        c0 = n0; c1 = n1; c2 = n2; c3 = n3;
    }
    // u = (word + 0.5) 2^-32: exact in double (a 32-bit word plus a half has 33 significant bits)
    const creal twoPowMinus32 = (creal) 2.3283064365386963e-10;
    MPCUniforms result;
    result.u[0] = ((creal) c0 + (creal) 0.5) * twoPowMinus32;
    result.u[1] = ((creal) c1 + (creal) 0.5) * twoPowMinus32;
    result.u[2] = ((creal) c2 + (creal) 0.5) * twoPowMinus32;
    result.u[3] = ((creal) c3 + (creal) 0.5) * twoPowMinus32;
    return result;
}

"""One constitutive library shared by MPM, SPH and FEM: EOS, strength, failure."""

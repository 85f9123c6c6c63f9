robot head "a 3-PRS head";
pose { z: length; alpha: angle; beta: angle; }
depends { x: length; y: length; }
// The third parasitic coordinate in a block of its own.
depends { psi: angle; }

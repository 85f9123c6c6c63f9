robot head "a 3-PRS head";
pose { z: length; alpha: angle; beta: angle; }
// `z` is an independent coordinate already.
depends { x: length; y: length; z: length; }

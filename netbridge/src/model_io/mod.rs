//! Head-model files: the open npz layout, FLAME texture and eyelid files.

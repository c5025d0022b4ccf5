"""ReCon: reconfiguration of a partially valid plan by a new allocation of modalities (Ch. 4-5)."""

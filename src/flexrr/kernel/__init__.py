"""Numeric kernels (Ch. 8 of the thesis): regressed goal conditions for every suffix of a plan.

``regress`` builds K⁰ … Kⁿ (Alg. 6-8), ``monitor`` classifies a plan from a
state and a kernel (Def. 17), ``safe`` finds the safe execution modalities of
the next step (Def. 18, Alg. 9), ``replan`` plans towards a kernel instead of
the goal (§8.4.3), ``shortcut`` drops the steps a state does not need (the
latest kernel that holds, as in Fikes' triangle tables); ``kernel`` holds the
data types, ``substitute`` the ⊕ operator (Alg. 8), ``normal`` the
simplification, ``notation`` the text.
"""

robot: {m_c_kg: [1,2]}
loop: {rate_hz: abc}
